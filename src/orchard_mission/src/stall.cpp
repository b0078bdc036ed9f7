// Stall monitor.
#include "orchard_mission/stall.hpp"

#include <algorithm>
#include <iomanip>
#include <sstream>

#include "orchard_common/data_file.hpp"

namespace orchard_mission {

using orchard_common::DataNode;
using orchard_map::Label;

const char* stallActionName(StallAction a) {
  switch (a) {
    case StallAction::kReplan:
      return "replan";
    case StallAction::kWaitIdle:
      return "wait_idle";
    case StallAction::kNextTask:
      return "next_task";
    case StallAction::kAskOperator:
      return "ask_operator";
  }
  return "?";
}

StallParams StallParams::load(const DataNode& n) {
  n.allowOnly({"min_progress", "states"});
  StallParams p;
  p.min_progress = n["min_progress"].asDouble(0.05, 10.0);
  const DataNode states = n["states"];
  std::array<bool, orchard_map::kNumLabels> given{};
  for (const std::string& name : states.keys()) {
    const DataNode e = states[name];
    int label = 0;
    for (int l = 1; l <= orchard_map::kNumLabels; ++l)
      if (name == orchard_map::labelName(static_cast<Label>(l))) label = l;
    if (label == 0) e.fail("unknown semantic state `" + name + "`");
    e.allowOnly({"timeout", "try"});
    StallRule r;
    r.timeout = e["timeout"].asDouble(1.0, 3600.0);
    const DataNode tries = e["try"];
    for (std::size_t i = 0; i < tries.size(1); ++i) {
      const DataNode a = tries.at(i);
      const std::string s = a.asString();
      if (s == "replan") {
        r.actions.push_back(StallAction::kReplan);
      } else if (s == "wait_idle") {
        r.actions.push_back(StallAction::kWaitIdle);
      } else if (s == "next_task") {
        r.actions.push_back(StallAction::kNextTask);
      } else if (s == "ask_operator") {
        r.actions.push_back(StallAction::kAskOperator);
      } else {
        a.fail("must be replan, wait_idle, next_task or ask_operator");
      }
    }
    if (r.actions.back() != StallAction::kAskOperator)
      tries.fail("must end with ask_operator: a stall is never sat out silently");
    if (std::count(r.actions.begin(), r.actions.end(), StallAction::kAskOperator) != 1)
      tries.fail("ask_operator comes once, last");
    p.by_state[static_cast<std::size_t>(label - 1)] = r;
    given[static_cast<std::size_t>(label - 1)] = true;
  }
  for (int l = 1; l <= orchard_map::kNumLabels; ++l)
    if (!given[static_cast<std::size_t>(l - 1)])
      states.fail(std::string("must give every semantic state: ") +
                  orchard_map::labelName(static_cast<Label>(l)) + " is missing");
  return p;
}

void StallMonitor::describe() {
  std::ostringstream o;
  o << std::fixed << std::setprecision(0) << "stall: no progress for " << s_.duration << " s in "
    << orchard_map::labelName(state_) << (blocking_.empty() ? "" : " (" + blocking_ + ")");
  switch (s_.action) {
    case StallAction::kReplan:
      o << "; trying a fresh plan round it";
      break;
    case StallAction::kWaitIdle:
      o << "; waiting with the engine at idle";
      break;
    case StallAction::kNextTask:
      o << "; taking the next task first, coming back later";
      break;
    case StallAction::kAskOperator:
      o << "; stopped, an operator must resolve it (/mission/resume)";
      break;
  }
  o << " [" << s_.attempt + 1 << "/" << p_.rule(state_).actions.size() << "]";
  s_.reason = o.str();
}

const StallStatus& StallMonitor::update(double stamp, double progress, Label state,
                                        const std::string& blocking, bool active) {
  if (!started_ || !active) {
    started_ = true;
    best_ = std::max(best_, progress);
    best_t_ = stamp;  // time does not count while paused, stopped or finished
    if (!active && !s_.stalled) s_.duration = 0.0;
    if (!active) return s_;
  }
  if (progress >= best_ + p_.min_progress) {
    best_ = progress;
    best_t_ = stamp;
    s_.stalled = false;
    s_.attempt = -1;
    s_.reason.clear();
  }
  s_.duration = std::max(0.0, stamp - best_t_);
  if (!s_.stalled) {
    if (s_.duration < p_.rule(state).timeout) return s_;
    state_ = state;
    blocking_ = blocking.empty() ? "nothing seen in the way" : blocking;
    s_.stalled = true;
    s_.since = best_t_;
    s_.attempt = 0;
    s_.action = p_.rule(state_).actions.front();
    attempt_t_ = stamp;
    ++s_.count;
  } else if (s_.action != StallAction::kAskOperator &&
             stamp - attempt_t_ >= p_.rule(state_).timeout) {
    advance(stamp);
    if (!blocking.empty()) blocking_ = blocking;
  }
  describe();
  return s_;
}

void StallMonitor::advance(double stamp) {
  ++s_.attempt;
  s_.action = p_.rule(state_).actions.at(static_cast<std::size_t>(s_.attempt));
  attempt_t_ = stamp;
}

void StallMonitor::skip(double stamp) {
  if (!s_.stalled || s_.action == StallAction::kAskOperator) return;
  advance(stamp);
  describe();
}

void StallMonitor::restart(double stamp, double progress) {
  resume(stamp);
  best_ = progress;
}

void StallMonitor::resume(double stamp) {
  best_t_ = stamp;
  s_.stalled = false;
  s_.attempt = -1;
  s_.duration = 0.0;
  s_.reason.clear();
}

void ProgressRate::update(double stamp, double progress) {
  if (!q_.empty() && stamp < q_.back().first) q_.clear();  // time jumped back (bag loop)
  q_.emplace_back(stamp, progress);
  while (q_.size() > 2 && q_.front().first < stamp - window_) q_.pop_front();
}

double ProgressRate::eta(double remaining) const {
  if (q_.size() < 2) return -1.0;
  const double dt = q_.back().first - q_.front().first;
  const double ds = q_.back().second - q_.front().second;
  if (dt < 0.25 * window_ || ds <= 0.0) return -1.0;
  return std::max(0.0, remaining) * dt / ds;
}

}  // namespace orchard_mission
