// Car-like route planning with OMPL (SPEC.md section 5): Dubins curves (trailer hitched:
// forward only) or Reeds-Shepp curves with the tractor's minimum turning radius, headland
// turns between lane ends, avoidance routes to a short-term destination 10-15 m ahead on the
// current path, collision checking of the tractor footprint (oriented rectangle) against the
// map (tree rows, structures) and an abstract obstacle query (the OctoMap grid implements it
// later). OMPL headers stay in planner.cpp. ROS-free; time limits are the only wall-clock
// use (OMPL's planner termination). Sampled results are reproducible through iteration
// limits and a fixed seed as long as time_limit is not what stops a run, and only for the
// same sequence of calls in a process (OMPL's RNG is global, seeded once).
//
// Obstacle queries on a grid (OctoMap): the default footprintCollides samples the rectangle
// every resolution() m (~700 lookups per pose at 0.1 m); a grid should override it (e.g. a
// distance map or the cells under the rectangle) for the sampling planner to stay fast.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "orchard_map/geofence.hpp"
#include "orchard_map/orchard_map.hpp"
#include "orchard_mission/mission.hpp"
#include "orchard_mission/path.hpp"

namespace orchard_mission {

/// Obstacles the sensors see (not in the map). Implementations: an OctoMap / occupancy grid
/// (later), DiscObstacles below (actors, tests).
class ObstacleQuery {
 public:
  virtual ~ObstacleQuery() = default;
  /// Is the ground point (x, y) occupied?
  virtual bool occupied(double x, double y) const = 0;
  /// Does the footprint at `pose` touch an obstacle? Default: samples the rectangle every
  /// resolution() m (edges included) through occupied().
  virtual bool footprintCollides(const Pose2& pose, const Footprint& footprint) const;
  /// Sampling step for the default footprintCollides (the grid's cell size), m.
  virtual double resolution() const { return 0.1; }
};

/// Circular obstacles (e.g. people, boxes from a detector or a scenario), exact tests.
class DiscObstacles : public ObstacleQuery {
 public:
  struct Disc {
    Point2 centre{0.0, 0.0};
    double radius = 0.3;
  };
  DiscObstacles() = default;
  explicit DiscObstacles(std::vector<Disc> discs) : discs_(std::move(discs)) {}
  void add(const Point2& c, double radius) { discs_.push_back({c, radius}); }
  bool occupied(double x, double y) const override;
  bool footprintCollides(const Pose2& pose, const Footprint& footprint) const override;
  const std::vector<Disc>& discs() const { return discs_; }

 private:
  std::vector<Disc> discs_;
};

struct PlannerParams {
  double clearance = 0.3;  ///< m kept between the footprint and trunks/rows/structures
  double step = 0.1;       ///< m between path samples
  /// m between collision checks along a path / OMPL motion (fraction set from this).
  double check_step = 0.2;
  /// s wall-clock cap of one sampling-planner call (all runs): 40 ms, so that a whole request
  /// (direct checks, via poses, simplification, resampling) stays within 50 ms
  double time_limit = 0.04;
  /// s wall-clock cap of one sampling call while the whole mission is planned at start
  /// (missionPath): not real time, so the iteration cap decides and the plan does not depend
  /// on the machine's load (with 40 ms a loaded 2-core machine lost turns that fit)
  double mission_time_limit = 2.0;
  unsigned max_iterations = 4000;  ///< iteration cap of one run (reproducible results)
  unsigned restarts = 4;           ///< sampling-planner runs; the shortest solution is kept
  unsigned seed = 1;               ///< OMPL RNG seed (set once per process, first Planner)
  double bounds_margin = 12.0;     ///< m around start and goal for the sampling planner
  /// Short-term destination on the current path (SPEC.md: 10-15 m ahead): at least
  /// avoid_return past the end of the blocked stretch, within [avoid_min_ahead,
  /// avoid_max_ahead]. A radius-4.5 m S-curve shifts 1.5 m sideways in about 5.5 m.
  double avoid_min_ahead = 10.0;
  double avoid_max_ahead = 15.0;
  double avoid_return = 6.0;
  /// Lateral offsets (m, both sides) of the via poses beside the blocked stretch tried before
  /// the sampling planner.
  std::vector<double> via_offsets = {1.5, 2.0, 2.5, 3.0, 3.5};
  /// m the headland turn goes beyond the ends of the rows it crosses (settling straight).
  double approach = 4.0;
  /// Geofence: every corner of the footprint stays within this margin (m) of the map's zones
  /// (orchard_map::Geofence; config/watchdog.yaml `plan_margin`, below the `margin` at which
  /// the watchdog stops base_link: the rest is room for tracking errors). Negative: no
  /// geofence. A map without zones has none either.
  double geofence_margin = 1.5;
};

/// Outcome of an avoidance request (SPEC.md: no obstacle -> direct path or no path;
/// obstacle -> avoidance path or no path).
struct AvoidanceResult {
  enum class Status { kDirect, kAvoidance, kNone };
  Status status = Status::kNone;
  Path path;             ///< to the short-term destination (kDirect: the current path's piece)
  double goal_s = 0.0;   ///< s of the short-term destination on the current path
  bool sampled = false;  ///< the sampling planner was needed
};
const char* statusName(AvoidanceResult::Status s);  ///< "direct", "avoidance", "none"

/// The first point of an avoidance `route` that leaves `current` (farther than `tolerance` m
/// from its samples between s_from and s_to) where `allowed` (e.g. the rule table's obstacle
/// behaviour at the map's label there) says no manoeuvre may be driven; nullopt when there is
/// none. A route that rejoins the path only inside a lane's rows is such a manoeuvre there.
std::optional<Point2> manoeuvreWhereForbidden(const Path& route, const Path& current, double s_from,
                                              double s_to,
                                              const std::function<bool(const Point2&)>& allowed,
                                              double tolerance = 0.15);

class Planner {
 public:
  Planner(const orchard_map::OrchardMap& map, const TractorSpec& tractor,
          PlannerParams params = {});
  ~Planner();
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  /// Obstacle query consulted besides the map (nullptr: none). Not owned.
  void setObstacles(const ObstacleQuery* obstacles) { obstacles_ = obstacles; }
  const Footprint& footprint() const { return footprint_; }
  bool reverseAllowed() const { return !tractor_.trailer && !forward_only_; }

  /// Footprint at pose touches a trunk/row (inflated by clearance), a structure or an
  /// obstacle, or leaves the geofence.
  bool collides(const Pose2& pose) const;
  /// Same, map and geofence only (no obstacle query).
  bool collidesWithMap(const Pose2& pose) const;
  /// A corner of the footprint at pose is outside the geofence (false without one).
  bool outsideGeofence(const Pose2& pose) const;
  /// A sample of the path (every check_step) is outside the geofence.
  bool pathLeavesGeofence(const Path& path) const;
  const orchard_map::Geofence* geofence() const { return fence_ ? &*fence_ : nullptr; }
  /// Any sample of the path (checked every check_step) collides.
  bool pathCollides(const Path& path) const;
  /// First s in [s_from, s_to] (checked every check_step) where the footprint collides, or
  /// nullopt: the look-ahead obstacle check (ObstacleStatus::on_path / distance = s - s_now).
  std::optional<double> firstCollision(const Path& path, double s_from, double s_to) const;

  /// Shortest Dubins / Reeds-Shepp curve from a to b (no collision check).
  Path curve(const Pose2& a, const Pose2& b) const;
  /// Collision-free path from a to b: the direct curve when free, else the sampling planner
  /// (RRT in the Dubins space, RRT-Connect in the Reeds-Shepp space, best of `restarts` runs);
  /// nullopt when none found within the limits.
  std::optional<Path> connect(const Pose2& a, const Pose2& b, bool* sampled = nullptr) const;

  /// Headland turn from the exit of lane `from` to the entry of lane `to` (lead_in beyond the
  /// row ends): straight into the headland past the ends of every row the turn crosses, then
  /// the curve; when that collides, a sampled route. nullopt: no turn found.
  std::optional<Path> headlandTurn(const orchard_map::Lane& from, bool from_forward,
                                   const orchard_map::Lane& to, bool to_forward, double lead_in,
                                   bool* sampled = nullptr) const;

  /// Short-term destination ahead of s_now on `current`: direct (the path itself is free up
  /// to avoid_max_ahead), avoidance (a collision-free route from `pose` to the destination:
  /// first two curves through a via pose beside the blocked stretch, the shortest free one of
  /// via_offsets; else connect()), or none.
  /// `thorough` (a stall's fresh plan, not in real time): destinations up to twice
  /// avoid_max_ahead and the sampler's mission_time_limit.
  AvoidanceResult avoid(const Path& current, double s_now, const Pose2& pose,
                        bool thorough = false) const;

  /// Preferred path along a lane: its centre line extended by lead_in at both ends.
  static Path lanePath(const orchard_map::Lane& lane, bool forward, double lead_in,
                       double step = 0.1);
  /// The mission as one path (lanes, turns, go-tos), with the start s of every task (a lane
  /// task starts at its entry pose, lead_in before the rows; a transit from a go-to to the
  /// next lane belongs to the go-to);
  /// throws std::runtime_error naming the task when no turn/transit is found -- unless
  /// `stop_reason` is given: then the path ends with the last task that could be planned
  /// (task_start_s lists those only) and *stop_reason says which task could not and why
  /// (empty when every task was planned). The mission then halts there and reports.
  Path missionPath(const Mission& mission, std::vector<double>* task_start_s = nullptr,
                   std::string* stop_reason = nullptr) const;

 private:
  std::optional<Path> sample(const Pose2& a, const Pose2& b) const;
  /// First s in [s_from, s_to], sampled every check_step (both ends included), where `hit`
  /// holds for the path's pose, or nullopt.
  std::optional<double> firstSample(const Path& path, double s_from, double s_to,
                                    const std::function<bool(const Pose2&)>& hit) const;

  const orchard_map::OrchardMap& map_;
  TractorSpec tractor_;
  PlannerParams params_;
  /// the sampling planner's wall-clock cap now: time_limit, or mission_time_limit while
  /// missionPath runs
  mutable double time_limit_ = 0.0;
  /// missionPath tries each turn and transit forward only first: a three-point turn (Reeds-
  /// Shepp, reversing) only where no forward one fits (the shortest Reeds-Shepp curve may
  /// reverse for tens of metres where a loop forward fits)
  mutable bool forward_only_ = false;
  Footprint footprint_;
  const ObstacleQuery* obstacles_ = nullptr;
  struct Segment2 {
    Point2 a, b;
    double radius;
  };
  std::vector<Segment2> map_segments_;  ///< rows (trunk radius) and structures (0), inflated
  std::optional<orchard_map::Geofence> fence_;
};

}  // namespace orchard_mission
