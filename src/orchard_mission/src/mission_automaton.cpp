// Mission supervisor automaton from its data file.
#include "orchard_mission/mission_automaton.hpp"

#include <algorithm>
#include <cctype>
#include <sstream>

#include "orchard_common/data_file.hpp"

namespace orchard_mission {

using orchard_common::DataNode;

namespace {

constexpr const char* kConditionNames[kNumConditions] = {
    "finished",      "stop_rule",       "paused",           "operator_needed", "stall_wait",
    "stall_replan",  "obstacle",        "on_path",          "mover",           "obstacle_recent",
    "avoid_allowed", "avoidance_found", "on_avoidance_path"};

std::optional<Command> commandFromName(const std::string& s) {
  for (Command c : {Command::kContinue, Command::kAvoid, Command::kHalt, Command::kStop})
    if (s == commandName(c)) return c;
  return std::nullopt;
}

bool contains(const std::vector<Condition>& v, Condition c) {
  return std::find(v.begin(), v.end(), c) != v.end();
}

// A transition deciding `c` alone for every mode, with a command that does not move.
bool guards(const Transition& t, Condition c) {
  return t.from.empty() && t.none.empty() && t.all.size() == 1 && t.all[0] == c && !t.moves();
}

}  // namespace

const char* commandName(Command c) {
  switch (c) {
    case Command::kContinue:
      return "continue";
    case Command::kAvoid:
      return "avoid";
    case Command::kHalt:
      return "halt";
    case Command::kStop:
      return "stop";
  }
  return "?";
}

const char* conditionName(Condition c) { return kConditionNames[static_cast<int>(c)]; }

std::optional<Condition> conditionFromName(const std::string& name) {
  for (int i = 0; i < kNumConditions; ++i)
    if (name == kConditionNames[i]) return static_cast<Condition>(i);
  return std::nullopt;
}

MissionAutomaton MissionAutomaton::load(const DataNode& root) {
  root.allowOnly({"initial", "transitions"});
  MissionAutomaton a;
  const DataNode list = root["transitions"];
  const std::size_t n = list.size(1);
  for (std::size_t i = 0; i < n; ++i) {
    const DataNode e = list.at(i);
    e.allowOnly({"from", "if", "mode", "command", "path", "idle"});
    Transition t;
    if (const auto f = e.optional("from")) t.from = f->asStrings();
    if (const auto c = e.optional("if")) {
      for (std::size_t k = 0; k < c->size(); ++k) {
        const DataNode cn = c->at(k);
        std::string name = cn.asString();
        const bool negated = name[0] == '!';
        if (negated) name.erase(0, 1);
        const auto cond = conditionFromName(name);
        if (!cond) {
          std::string known;
          for (const char* k2 : kConditionNames)
            known += std::string(known.empty() ? "" : ", ") + k2;
          cn.fail("unknown condition (known: " + known + "; `!name` negates)");
        }
        if (contains(t.all, *cond) || contains(t.none, *cond)) cn.fail("condition given twice");
        (negated ? t.none : t.all).push_back(*cond);
      }
    }
    const DataNode mode = e["mode"];
    t.mode = mode.asString();
    for (char ch : t.mode)
      if (!std::islower(static_cast<unsigned char>(ch)) && ch != '_')
        mode.fail("a mode name is lower case letters and `_`");
    const DataNode cmd = e["command"];
    const auto c = commandFromName(cmd.asString());
    if (!c) cmd.fail("must be continue, avoid, halt or stop");
    t.command = *c;
    const DataNode path = e["path"];
    t.path = path.asString();
    if (t.path != "direct" && t.path != "avoidance" && t.path != "none")
      path.fail("must be direct, avoidance or none");
    t.idle = e.get("idle", false);
    if (t.idle && t.moves()) e["idle"].fail("an idle engine is for transitions that stand still");
    // Never avoid without a path or where the rules forbid it; an avoidance route already
    // planned is driven on where avoiding is not allowed only with nothing in the way.
    if ((t.command == Command::kAvoid || t.path == "avoidance") && t.moves() &&
        ((!contains(t.all, Condition::kAvoidAllowed) &&
          (t.command == Command::kAvoid || !contains(t.none, Condition::kObstacle))) ||
         (t.command == Command::kAvoid && !contains(t.all, Condition::kAvoidanceFound)))) {
      cmd.fail(t.command == Command::kAvoid
                   ? "avoid needs the conditions avoid_allowed and avoidance_found"
                   : "driving an avoidance path needs the condition avoid_allowed (or "
                     "!obstacle: the route back, nothing in the way)");
    }
    if (t.moves() && t.path == "none") path.fail("a transition that moves follows a path");
    if (!t.moves() && t.path != "none") path.fail("a transition that stands still has path none");
    a.transitions_.push_back(std::move(t));
  }
  const Transition& last = a.transitions_.back();
  if (!last.from.empty() || !last.all.empty() || !last.none.empty())
    list.at(n - 1).fail("the last transition must be unconditional (no from, no if)");
  // Safety order: these are decided before anything moves.
  const auto first_move = std::find_if(a.transitions_.begin(), a.transitions_.end(),
                                       [](const Transition& t) { return t.moves(); });
  for (Condition c : {Condition::kFinished, Condition::kStopRule, Condition::kOperatorNeeded,
                      Condition::kPaused, Condition::kObstacle}) {
    if (c == Condition::kObstacle) {
      // an obstacle may be avoided first; nothing else may move past it
      const auto guard = std::find_if(a.transitions_.begin(), a.transitions_.end(),
                                      [&](const Transition& t) { return guards(t, c); });
      const auto first_continue =
          std::find_if(a.transitions_.begin(), a.transitions_.end(),
                       [](const Transition& t) { return t.command == Command::kContinue; });
      if (guard == a.transitions_.end() || guard > first_continue)
        list.fail(
            "needs a transition `if: [obstacle]` that halts or stops before the first that "
            "continues");
      continue;
    }
    const auto guard = std::find_if(a.transitions_.begin(), a.transitions_.end(),
                                    [&](const Transition& t) { return guards(t, c); });
    if (guard == a.transitions_.end() || guard > first_move) {
      list.fail(std::string("needs a transition `if: [") + conditionName(c) +
                "]` that halts or stops before the first that moves");
    }
  }
  const std::vector<std::string> modes = a.modes();
  for (std::size_t i = 0; i < n; ++i) {
    for (const std::string& f : a.transitions_[i].from)
      if (std::find(modes.begin(), modes.end(), f) == modes.end())
        list.at(i)["from"].fail("mode `" + f + "` is not the mode of any transition");
  }
  const DataNode init = root["initial"];
  a.initial_ = init.asString();
  if (std::find(modes.begin(), modes.end(), a.initial_) == modes.end())
    init.fail("is not the mode of any transition");
  return a;
}

MissionAutomaton MissionAutomaton::loadFile(const std::string& path) {
  return load(DataNode::loadFile(path));
}

MissionAutomaton MissionAutomaton::loadString(const std::string& yaml, const std::string& source) {
  return load(DataNode::loadString(yaml, source));
}

const Transition& MissionAutomaton::step(const std::string& mode,
                                         const MissionConditions& c) const {
  for (const Transition& t : transitions_) {
    if (!t.from.empty() && std::find(t.from.begin(), t.from.end(), mode) == t.from.end()) continue;
    if (std::all_of(t.all.begin(), t.all.end(), [&](Condition k) { return c[k]; }) &&
        std::none_of(t.none.begin(), t.none.end(), [&](Condition k) { return c[k]; }))
      return t;
  }
  return transitions_.back();
}

std::vector<std::string> MissionAutomaton::modes() const {
  std::vector<std::string> m;
  for (const Transition& t : transitions_)
    if (std::find(m.begin(), m.end(), t.mode) == m.end()) m.push_back(t.mode);
  return m;
}

}  // namespace orchard_mission
