// Path tracking by pure pursuit (rear-axle reference, bicycle model): the command (speed,
// front-wheel steering angle) for the next 0.5-1 m of travel, within the tractor's steering
// limit and the rules' speed limit, plus the lateral and heading errors. Reverse sections of
// Reeds-Shepp paths are tracked backwards. ROS-free.
#pragma once

#include "orchard_mission/path.hpp"

namespace orchard_mission {

struct TrackerParams {
  double lookahead_min = 2.5;   ///< m
  double lookahead_gain = 1.0;  ///< s: lookahead = clamp(gain * |v|, min, max)
  double lookahead_max = 5.0;   ///< m
  double max_decel = 0.5;       ///< m/s^2 for stopping at the path end or a cusp
  double min_speed = 0.2;       ///< m/s creeping speed before the end / a cusp
  /// m/s at most when reversing (three-point turns): pure pursuit backwards is the less
  /// stable direction, and the driver's view is forward
  double max_reverse_speed = 1.0;
  double goal_tolerance = 0.3;  ///< m from the path end = finished
  double search_window = 5.0;   ///< m ahead of the last progress searched for the nearest point
};

struct TrackerOutput {
  double speed = 0.0;           ///< m/s, negative when reversing
  double steering_angle = 0.0;  ///< rad, + = left
  double curvature = 0.0;       ///< commanded 1/m in travel direction
  double lateral_error = 0.0;   ///< m, + = vehicle left of the path
  double heading_error = 0.0;   ///< rad, vehicle yaw minus path yaw
  double s = 0.0;               ///< progress along the path
  bool finished = false;
};

class PathTracker {
 public:
  PathTracker(const TractorSpec& tractor, TrackerParams params = {});
  /// New path; progress restarts at s0.
  void setPath(Path path, double s0 = 0.0);
  const Path& path() const { return path_; }
  /// Command for the pose (rear axle, map frame) at the current speed, limited to speed_limit.
  TrackerOutput update(const Pose2& pose, double current_speed, double speed_limit);
  double progress() const { return s_; }

 private:
  TractorSpec tractor_;
  TrackerParams params_;
  Path path_;
  double s_ = 0.0;
};

}  // namespace orchard_mission
