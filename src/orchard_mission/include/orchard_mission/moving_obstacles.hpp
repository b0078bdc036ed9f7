// Moving obstacles (people walking, animals): the unmapped obstacle cells (ObstacleCells) are
// clustered, the clusters tracked over time with a velocity from a least-squares fit of their
// centroids over the last `window` seconds, and each moving track predicted at constant velocity
// against the tractor's own motion along its path. The mission supervisor yields (halts) when
// continuing would bring a moving obstacle within `margin` of the footprint during the next
// `horizon` seconds while standing still would not. It goes on when only standing would
// conflict (the obstacle crosses behind a tractor that keeps moving). When both would (a walker
// heading for the spot where the tractor stands and where it is going), the later conflict
// wins, a tie (within prefer_moving_by) going to standing. ROS-free; time from the stamps.
//
// The OctoMap grid keeps a hit for hit_ttl (3 s) unless a later beam carves it, so a walking
// person leaves a short trail of cells: the whole cluster is shifted along the prediction,
// which is conservative (the trail is predicted ahead as well).
#pragma once

#include <cstddef>
#include <deque>
#include <optional>
#include <vector>

#include "orchard_mission/path.hpp"

namespace orchard_mission {

struct MovingObstacleParams {
  double link = 0.45;    ///< m: cells closer than this are one cluster (two grid cells)
  double gate = 1.2;     ///< m: association gate around the predicted centroid
  double window = 1.0;   ///< s of centroid history for the velocity fit
  double max_age = 0.6;  ///< s without observation before a track is dropped
  /// s a MOVING track is kept (and predicted on at its velocity) without observation: a walker
  /// does not vanish, the sensors lost it (occlusion, or the blind zone beside and behind the
  /// forward-looking laser and camera); the tractor does not drive on while it may be there
  double max_age_moving = 2.0;
  double min_speed = 0.35;     ///< m/s: slower tracks count as standing (the path check's job)
  double min_track_age = 0.4;  ///< s of history before a track may count as moving
  double max_speed = 4.0;      ///< m/s: faster is an association error, not an obstacle
  /// m: a cluster wider than this is not a person or animal (a hedge the map lacks) and is not
  /// tracked as moving
  double max_extent = 4.0;
  /// s of prediction: the braking time from the headland speed (2.5 m/s at 0.8 m/s^2: 3.1 s)
  /// plus the time a walker needs to cross the footprint and its margins (1.3 m/s: 3 s)
  double horizon = 6.0;
  double step = 0.1;  ///< s between predicted instants
  /// m between the predicted obstacle cells and the footprint: person radius (0.3) + the
  /// velocity error of 0.1 m/s over 4 s (0.4)
  double margin = 0.7;
  /// s: when standing still would be met as well, driving on is chosen only if its conflict
  /// comes this much later than standing's (the tractor gets out of the mover's way)
  double prefer_moving_by = 1.0;
  std::size_t max_cells = 24;  ///< cells of a cluster used in the prediction (evenly sampled)
  void validate() const;       ///< std::invalid_argument naming the field and value
};

struct MovingTrack {
  int id = 0;
  Point2 centroid{0.0, 0.0};
  Point2 velocity{0.0, 0.0};
  double extent = 0.0;  ///< m, largest cell distance from the centroid
  double first_seen = 0.0, last_seen = 0.0;
  bool moving = false;
  std::vector<Point2> cells;  ///< relative to the centroid (at most max_cells)
  std::deque<std::pair<double, Point2>> history;
};

enum class Yield { kNone, kHalt };

struct YieldDecision {
  Yield yield = Yield::kNone;
  bool conflict_moving = false;    ///< continuing at `speed` meets a moving obstacle
  bool conflict_standing = false;  ///< standing still meets one (it walks into the tractor)
  double time = 0.0;               ///< s until the first predicted conflict when continuing
  int track = -1;                  ///< the track of that conflict
};

/// The highest speed (m/s) at which the tractor still stops before a walker coming head on at
/// `walker_speed` from the edge of what the sensors see, `range_ahead` m ahead of the front:
/// reaction (detection, tracking, actuation) at constant speed, then braking at `deceleration`,
/// while the walker keeps coming, with `margin` m left. Solves
///   v^2 / (2 a) + v (t_r + v_w / a) + v_w t_r + margin = range_ahead   for v >= 0
/// (0 when even standing still leaves less than the margin). std::invalid_argument on
/// non-finite or non-positive range / deceleration, negative times or speeds.
double sensingSpeedLimit(double range_ahead, double deceleration, double reaction,
                         double walker_speed, double margin);

class MovingObstacles {
 public:
  explicit MovingObstacles(MovingObstacleParams p = {});
  /// The unmapped obstacle cells (centres, map frame) seen at `stamp`. A stamp earlier than the
  /// last one (time jump back) drops every track first.
  void update(double stamp, const std::vector<Point2>& cells);
  const std::vector<MovingTrack>& tracks() const { return tracks_; }
  std::size_t movingCount() const;
  /// The decision for a tractor at arc length `s_now` of `path` that would drive on at `speed`
  /// (m/s, >= 0) from `stamp`; predictions start from each track's last observation.
  YieldDecision decide(const Path& path, double s_now, double speed, const Footprint& footprint,
                       double stamp) const;
  /// First predicted conflict (s from `stamp`) of a tractor moving at `speed` along `path`.
  std::optional<std::pair<double, int>> firstConflict(const Path& path, double s_now, double speed,
                                                      const Footprint& footprint,
                                                      double stamp) const;
  const MovingObstacleParams& params() const { return p_; }

 private:
  MovingObstacleParams p_;
  std::vector<MovingTrack> tracks_;
  int next_id_ = 1;
  double last_stamp_ = -1e300;
};

}  // namespace orchard_mission
