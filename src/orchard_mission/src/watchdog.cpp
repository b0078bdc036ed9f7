#include "orchard_mission/watchdog.hpp"

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "orchard_common/data_file.hpp"

namespace orchard_mission {

using orchard_common::DataNode;

WatchdogConfig WatchdogConfig::load(const DataNode& root) {
  root.allowOnly({"rate", "startup_grace", "lifelines", "geofence"});
  WatchdogConfig c;
  c.rate = root["rate"].asDouble(5.0, 1000.0);
  c.startup_grace = root["startup_grace"].asDouble(0.5, 600.0);
  const DataNode lines = root["lifelines"];
  const std::size_t n = lines.size(1);
  for (std::size_t i = 0; i < n; ++i) {
    const DataNode e = lines.at(i);
    e.allowOnly({"name", "topic", "timeout", "mission"});
    Lifeline l;
    l.name = e["name"].asString();
    l.topic = e["topic"].asString();
    // Below two check periods a lifeline trips on the watchdog's own jitter.
    l.timeout = e["timeout"].asDouble(2.0 / c.rate, 10.0);
    l.mission = e.get("mission", false);
    for (const Lifeline& o : c.lifelines)
      if (o.topic == l.topic) e["topic"].fail("is already watched by lifeline '" + o.name + "'");
    c.lifelines.push_back(l);
  }
  int missions = 0;
  for (const Lifeline& l : c.lifelines) missions += l.mission ? 1 : 0;
  if (missions != 1)
    lines.fail("exactly one lifeline must be the mission supervisor's heartbeat (mission: true)");
  const DataNode g = root["geofence"];
  g.allowOnly({"enabled", "margin", "plan_margin", "pose_topic"});
  c.geofence = g["enabled"].asBool();
  c.geofence_margin = g["margin"].asDouble(0.0, 1000.0);
  c.plan_margin = g["plan_margin"].asDouble(0.0, c.geofence_margin);
  c.pose_topic = g["pose_topic"].asString();
  return c;
}

WatchdogConfig WatchdogConfig::loadFile(const std::string& path) {
  return load(DataNode::loadFile(path));
}

WatchdogConfig WatchdogConfig::loadString(const std::string& yaml, const std::string& source) {
  return load(DataNode::loadString(yaml, source));
}

std::string WatchdogStatus::summary() const {
  if (reasons.empty()) return "all lifelines alive";
  std::string s;
  for (const std::string& r : reasons) s += (s.empty() ? "" : "; ") + r;
  return s;
}

double stopBeyondFence(const orchard_map::Geofence& fence, const orchard_common::Point2& p,
                       double yaw, double speed, double lateral_error, double max_lateral,
                       double reaction, double deceleration) {
  if (std::abs(lateral_error) <= max_lateral) return 0.0;
  const double v = std::abs(speed);
  const double d = v * reaction + v * v / (2.0 * std::max(deceleration, 1e-3));
  const double sign = speed < 0.0 ? -1.0 : 1.0;
  const orchard_common::Point2 stop =
      p + sign * d * orchard_common::Point2(std::cos(yaw), std::sin(yaw));
  return std::max(fence.outside(stop), fence.outside(p));
}

Watchdog::Watchdog(WatchdogConfig config, std::optional<orchard_map::Geofence> fence)
    : config_(std::move(config)), fence_(std::move(fence)), last_(config_.lifelines.size()) {
  if (config_.geofence && !fence_)
    throw std::invalid_argument("the watchdog's geofence is enabled but no map was given");
}

void Watchdog::heard(std::size_t i, double t, bool finished) {
  auto& last = last_.at(i);
  // The clock went back by more than a second (a bag looped, the simulator restarted): what
  // was heard before belongs to another time line; every lifeline starts afresh.
  if (last && t < *last - 1.0) {
    for (auto& l : last_) l.reset();
    started_.reset();
  }
  if (!last || t > *last) last = t;
  if (config_.lifelines[i].mission) finished_ = finished;
}

void Watchdog::pose(const orchard_common::Point2& p) {
  pose_ = p;
  outside_ = fence_ ? fence_->outside(p) : 0.0;
}

double Watchdog::silence(std::size_t i, double now) const {
  const auto& last = last_.at(i);
  return last ? now - *last : std::numeric_limits<double>::infinity();
}

WatchdogStatus Watchdog::check(double now) {
  WatchdogStatus s;
  bool mission_silent = false;
  if (!started_ || now < *started_) started_ = now;
  for (std::size_t i = 0; i < last_.size(); ++i) {
    const Lifeline& l = config_.lifelines[i];
    if (!last_[i]) {  // not started yet -- or gone before the watchdog (re)started
      if (now - *started_ <= config_.startup_grace) continue;
      std::ostringstream o;
      o << std::fixed << std::setprecision(1) << l.name << ": no " << l.topic << " since the "
        << "watchdog started " << now - *started_ << " s ago";
      s.reasons.push_back(o.str());
      s.stop = true;
      continue;
    }
    const double quiet = now - *last_[i];
    if (quiet <= l.timeout) continue;
    std::ostringstream o;
    o << std::fixed << std::setprecision(2) << l.name << ": no " << l.topic << " for " << quiet
      << " s (timeout " << l.timeout << " s)";
    s.reasons.push_back(o.str());
    s.stop = true;
    mission_silent = mission_silent || l.mission;
  }
  if (fence_ && config_.geofence && pose_ && outside_ > 0.0) {
    std::ostringstream o;
    o << std::fixed << std::setprecision(2) << "geofence: the estimated pose (" << pose_->x()
      << ", " << pose_->y() << ") is " << outside_ << " m outside the working area (map zones + "
      << config_.geofence_margin << " m)";
    s.reasons.push_back(o.str());
    s.stop = true;
  }
  s.expected_end = s.stop && mission_silent && finished_ && s.reasons.size() == 1;
  return s;
}

}  // namespace orchard_mission
