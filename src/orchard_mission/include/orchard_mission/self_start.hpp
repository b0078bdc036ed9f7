// Self-start without an operator pose: while the localiser is still initialising (it takes
// its position from the GNSS and its heading from a few metres of straight driving), the
// mission commands a slow straight alignment creep -- only where it is safe: the laser sees
// a free corridor ahead of the footprint for the rest of the creep plus a margin, and the
// semantic level (map-free: it needs no pose) is in a state the rules allow for the creep.
// When the creep has gone its maximum distance without a pose it stops and asks for an
// operator pose. Parameters: mission_rules.yaml `self_start:`. ROS-free.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "orchard_map/orchard_map.hpp"

namespace orchard_common {
class DataNode;
}

namespace orchard_mission {

struct SelfStartParams {
  double speed = 0.3;                      ///< m/s, straight ahead
  double max_distance = 8.0;               ///< m driven before giving up
  double clear_ahead = 3.0;                ///< m of free corridor beyond the rest of the creep
  double side_margin = 0.3;                ///< m each side of the footprint
  std::vector<orchard_map::Label> states;  ///< semantic states where the creep is allowed

  /// `self_start:` of the rules file (validated; DataFileError names field and value).
  static SelfStartParams load(const orchard_common::DataNode& n);
};

/// A laser scan in its own frame, mounted on base_link at (x, y) with yaw.
struct ScanView {
  double angle_min = 0.0, angle_increment = 0.0, range_min = 0.0, range_max = 0.0;
  std::vector<float> ranges;
  double mount_x = 0.0, mount_y = 0.0, mount_yaw = 0.0;
};

/// No return of the scan inside the rectangle of base_link x in [x_from, x_to] and
/// |y| <= half_width (returns below range_min or non-finite are no returns: REP-117).
bool corridorFree(const ScanView& scan, double x_from, double x_to, double half_width);

struct SelfStartInput {
  bool initialising = true;  ///< the localiser has no pose yet
  double driven = 0.0;       ///< m driven since the creep began (wheel odometry)
  bool scan_fresh = false;
  bool corridor_free = false;  ///< for the rest of the creep + clear_ahead
  bool use_semantic = true;
  bool semantic_fresh = false;
  orchard_map::Label semantic = orchard_map::Label::kOpenField;
};

struct SelfStartDecision {
  double speed = 0.0;    ///< commanded, straight ahead
  bool gave_up = false;  ///< creep exhausted without a pose: an operator pose is needed
  std::string status;    ///< for /mission/state and /diagnostics
  /// What kind of decision (creep, wait_scan, wait_obstacle, wait_semantic, no_creep_here,
  /// gave_up, localised): logs follow changes of it, not of the distance in `status`.
  std::string kind;
};

SelfStartDecision selfStartStep(const SelfStartParams& p, const SelfStartInput& in);

}  // namespace orchard_mission
