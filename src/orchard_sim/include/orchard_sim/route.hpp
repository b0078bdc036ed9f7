// The default mission route (INTERFACES.md "Scenario file", no mission given): cover every
// row of the map in a serpentine order with headland turns skipping rows as the turning
// radius needs, sprayer on inside treatment areas; and a pure-pursuit follower the
// simulator uses in open loop. ROS-free. (The mission planner of issue 7 replaces the
// route in closed loop.)
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "orchard_map/orchard_map.hpp"

namespace orchard_sim {

using Point2 = Eigen::Vector2d;

struct RoutePoint {
  Point2 p{0.0, 0.0};
  double speed = 1.0;  ///< m/s wanted here
  bool spray = false;  ///< sprayer on here (inside a treatment area listing "sprayer", in a lane)
  int task = 0;        ///< index into Route::tasks
};

struct Route {
  std::vector<RoutePoint> points;  ///< spaced at most 0.5 m apart
  std::vector<std::string> tasks;  ///< e.g. "lane d01|d02", "turn d01|d02 -> d03|d04"
  double length() const;
};

struct RouteParams {
  double turning_radius = 4.5;  ///< m
  double lane_speed = 1.5;      ///< m/s in lanes
  double headland_speed = 2.0;  ///< m/s in turns
  double spacing = 0.25;        ///< m between route points
  double lead_in = 4.0;         ///< m driven straight beyond the row ends before turning
};

/// Serpentine coverage of every lane of the map (all lanes of all blocks, block by block),
/// starting at the south end of the westernmost lane; consecutive lanes in a block are at
/// least 2 * turning_radius apart (rows are skipped) and the skipped ones are covered on
/// the way back. Headland turns are arcs of `turning_radius` joined by straights.
Route makeSerpentineRoute(const orchard_map::OrchardMap& map, const RouteParams& params);

/// `route` driven after `waypoints` (scenario `approach:`): the waypoints in order, then a
/// straight lead of `lead` m along the route's first segment into its first point; points every
/// params.spacing at params.headland_speed, sprayer off, task "approach" (appended to tasks).
/// No waypoints: the route unchanged.
Route prependApproach(const Route& route, const std::vector<Point2>& waypoints,
                      const RouteParams& params, double lead = 8.0);

/// Pure pursuit along a route.
class RouteFollower {
 public:
  RouteFollower(const Route& route, double wheelbase, double lookahead = 3.0);
  struct Command {
    double speed = 0.0;
    double steering = 0.0;
    bool spray = false;
    int task = 0;
    bool finished = false;
  };
  /// Command for the pose (rear axle, map frame); advances the progress along the route.
  Command update(double x, double y, double yaw);
  std::size_t progressIndex() const { return index_; }

 private:
  const Route& route_;
  double wheelbase_;
  double lookahead_;
  std::size_t index_ = 0;
};

}  // namespace orchard_sim
