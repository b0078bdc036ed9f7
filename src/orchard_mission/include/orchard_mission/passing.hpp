// Passing beside what stands (mission_rules.yaml `passing:`): an unmapped obstacle that is not
// tracked as moving (a person standing at the tree line, a crate) is passed at the speed whose
// lateral clearance it leaves, and is in the way (the rule table's halt or avoid) only when even
// the slowest pass would need more room than it leaves. The clearance needed at speed v is
//   c(v) = min_clearance + step_speed * (reaction + v / deceleration),
// the room a person who starts to move, slower than the moving-obstacle tracker's threshold
// (step_speed: faster ones are tracked and predicted), covers while the tractor reacts and
// brakes to a stop, plus min_clearance for the tracking and localisation error and the grid's
// quantisation. The tractor slows (reaction, then deceleration) so that it reaches the obstacle
// at that speed. ROS-free.
#pragma once

#include <limits>
#include <optional>

#include "orchard_mission/path.hpp"

namespace orchard_common {
class DataNode;
}

namespace orchard_mission {

class ObstacleCells;

struct PassingParams {
  double min_clearance = 0.05;  ///< m between footprint and obstacle cell at any speed
  double min_speed = 0.15;      ///< m/s: a pass slower than this is a halt (in the way)
  /// The machine's and the tracker's figures, not the rules' (the mission nodelet sets them
  /// from its parameters moving_min_speed, reaction_time and deceleration):
  double step_speed = 0.35;   ///< m/s a standing obstacle may move unnoticed
  double reaction = 0.6;      ///< s from a change to braking (detection, actuation)
  double deceleration = 0.8;  ///< m/s^2 of the mission's braking
  /// `passing:` of the rules file: min_clearance, min_speed (validated: file, field, value).
  static PassingParams load(const orchard_common::DataNode& n);
  /// std::invalid_argument naming the field and value.
  void validate() const;
  /// m of clearance needed to pass at v (m/s, >= 0).
  double clearance(double v) const;
  /// m/s: the highest speed whose clearance is <= d (infinity for infinite d; 0 below
  /// clearance(min_speed): in the way).
  double speedFor(double d) const;
  /// m/s allowed now, `ahead` m before a point where the clearance is d: reaction at constant
  /// speed, then braking to speedFor(d) by that point.
  double capAt(double d, double ahead) const;
};

struct PassingStatus {
  /// s on the path where an obstacle is closer than the slowest pass allows (in the way)
  std::optional<double> blocked_s;
  double speed_cap = std::numeric_limits<double>::infinity();  ///< m/s, capAt over the stretch
  double clearance = std::numeric_limits<double>::infinity();  ///< m, smallest on the stretch
  Point2 where{0.0, 0.0};  ///< path point of the smallest clearance (for the report)
};

/// The footprint along `path` from s_from to s_to (every `step` m, both ends) against the
/// unmapped obstacle cells (ObstacleCells::clearance): the first s where one is in the way, and
/// the speed cap that passes the others slowly.
PassingStatus assessPassing(const Path& path, double s_from, double s_to,
                            const ObstacleCells& cells, const Footprint& footprint,
                            const PassingParams& p, double step);

/// The tractor's own course, not the planned path: the footprint swept from `pose` along an arc
/// of `curvature` (1/m, + = left, the steering commanded now) for `distance` m (forward, or
/// backwards when `reverse`), sampled every `step` m. The first distance along it where an
/// obstacle cell comes within the cells' margin, or nullopt. Catches what tracking error on a
/// tight route (pure pursuit cuts a corner) brings into the footprint that the path check of
/// the planned path does not see.
std::optional<double> courseCollision(const ObstacleCells& cells, const Pose2& pose,
                                      double curvature, double distance, bool reverse,
                                      const Footprint& footprint, double step = 0.1);

}  // namespace orchard_mission
