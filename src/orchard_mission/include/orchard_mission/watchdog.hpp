// The watchdog's logic (orchard_mission/Watchdog runs it in a process and launch of its own):
// it trips -- stop, sprayer off -- when a lifeline falls silent (the mission supervisor's
// heartbeat, the localiser's heartbeat; each topic and timeout from config/watchdog.yaml) or
// when the estimated pose leaves the geofence (the map's zones plus a margin). A lifeline
// counts from its first message; one never heard within `startup_grace` of the watchdog's
// own start trips it too (a watchdog respawned after the node it watches died never hears
// it), before that the node may still be starting and the drive's own dead-man holds. A mission
// supervisor that said "finished" and then went silent is the expected end: the stop is held, but
// reported as such. ROS-free; time from the arguments (the ROS clock: simulated or bag time in
// simulation).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "orchard_common/geometry.hpp"
#include "orchard_map/geofence.hpp"

namespace orchard_common {
class DataNode;
}

namespace orchard_mission {

struct Lifeline {
  std::string name;       ///< what it proves alive, for the operator ("localiser")
  std::string topic;      ///< any message type; its arrival is the heartbeat
  double timeout = 0.15;  ///< s of silence that trip the watchdog
  bool mission = false;   ///< the mission supervisor's heartbeat (frame_id "finished" at the end)
};

struct WatchdogConfig {
  double rate = 50.0;          ///< Hz: checks, and stop + sprayer off commands while tripped
  double startup_grace = 5.0;  ///< s a lifeline may be unheard after the watchdog starts
  std::vector<Lifeline> lifelines;
  bool geofence = true;
  double geofence_margin = 3.0;  ///< m beyond the map's zones
  /// m the planner keeps the footprint's corners within (<= geofence_margin)
  double plan_margin = 1.5;
  std::string pose_topic = "localisation/odometry";

  /// Validated: every error names the file, field and value (orchard_common::DataFileError).
  static WatchdogConfig load(const orchard_common::DataNode& root);
  static WatchdogConfig loadFile(const std::string& path);
  static WatchdogConfig loadString(const std::string& yaml, const std::string& source);
};

struct WatchdogStatus {
  bool stop = false;                 ///< command stop and sprayer off now
  bool expected_end = false;         ///< the mission finished and its supervisor exited
  std::vector<std::string> reasons;  ///< one per tripped condition, for logs and diagnostics
  std::string summary() const;       ///< reasons joined, or "all lifelines alive"
};

/// The mission supervisor's own guard, inside the watchdog's: a tractor off its path
/// (|lateral_error| > max_lateral, m; on its path the planner's plan_margin holds) that,
/// braking now (reaction s at `speed`, then `deceleration` m/s^2, straight along yaw), would
/// come to a stop beyond the fence. Returns the metres beyond (0: it stops inside).
double stopBeyondFence(const orchard_map::Geofence& fence, const orchard_common::Point2& p,
                       double yaw, double speed, double lateral_error, double max_lateral,
                       double reaction, double deceleration);

class Watchdog {
 public:
  /// `fence` may be empty when config.geofence is false; throws std::invalid_argument if the
  /// config wants a geofence and none is given.
  Watchdog(WatchdogConfig config, std::optional<orchard_map::Geofence> fence);

  const WatchdogConfig& config() const { return config_; }
  /// A message on lifeline i at time t; `finished`: the mission heartbeat said so.
  void heard(std::size_t i, double t, bool finished = false);
  /// The estimated pose (for the geofence; its freshness is the localiser lifeline's).
  void pose(const orchard_common::Point2& p);
  /// The verdict now; the first call is the watchdog's own start (startup_grace).
  WatchdogStatus check(double now);
  /// Seconds since lifeline i was last heard (infinity if never).
  double silence(std::size_t i, double now) const;
  bool heardOnce(std::size_t i) const { return last_.at(i).has_value(); }

 private:
  WatchdogConfig config_;
  std::optional<orchard_map::Geofence> fence_;
  std::vector<std::optional<double>> last_;
  std::optional<double> started_;  ///< first check: the watchdog's own start
  bool finished_ = false;
  std::optional<orchard_common::Point2> pose_;
  double outside_ = 0.0;
};

}  // namespace orchard_mission
