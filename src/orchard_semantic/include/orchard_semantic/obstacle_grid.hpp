// Obstacle grid for the mission planner (SPEC.md section 5 "Obstacle handling"): an OctoMap
// occupancy octree in the `map` frame fed with laser and stereo points (ray casting from the
// sensor origin: the space a ray crossed is carved free, its end cell is a hit), with ground
// removal, a rolling window around the tractor (bounded memory over hour-long missions) and
// collision queries for a footprint or a segment. ROS-free; OctoMap stays in
// src/obstacle_grid.cpp. Points in: map frame; everything out: map frame.
//
// Unknown space (never observed) counts as free in every query: the planner's obstacle
// avoidance is fed by what the sensors saw, like the chapter's "obstacle detected" rule.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <memory>
#include <vector>

namespace octomap {
class AbstractOccupancyOcTree;
}

namespace orchard_semantic {

class WindowOcTree;  // an OctoMap occupancy octree with window deletion (src/obstacle_grid.cpp)

enum class CellState { kUnknown, kFree, kOccupied };

struct ObstacleGridParams {
  double resolution = 0.2;  ///< m, leaf size
  double max_range = 10.0;  ///< m, rays longer than this are truncated (free only, no hit)
  /// Points within ground_band of the ground plane (signed height <= ground_band) are ground:
  /// their rays carve free space but their end cell is not marked. Same role as D_max.
  double ground_band = 0.15;
  double max_height = 4.0;  ///< m above the ground plane; higher points are ignored
  /// Rolling window: leaves whose centre is farther than window_radius (horizontally) from the
  /// tractor are deleted whenever the tractor has moved window_update_distance since the last
  /// clean-up (setTractorPosition).
  double window_radius = 25.0;
  double window_update_distance = 2.0;
  /// OctoMap sensor model (hit/miss probabilities, occupancy threshold).
  double prob_hit = 0.7;
  double prob_miss = 0.4;
  double occupancy_threshold = 0.5;

  /// Throws std::invalid_argument naming the field and value.
  void validate() const;
};

/// Oriented rectangle of the tractor (and implement) relative to base_link, and the height
/// band that matters for it.
struct Footprint {
  double front = 2.6;       ///< m ahead of base_link
  double rear = 0.6;        ///< m behind base_link
  double half_width = 0.8;  ///< m
  double z_min = 0.2;       ///< m, map frame height band of obstacles that can hit the tractor
  double z_max = 3.0;
};

struct CollisionResult {
  /// An occupied cell overlaps the footprint (its centre within the rectangle grown by half a
  /// cell).
  bool collision = false;
  /// Horizontal distance from the rectangle to the nearest occupied cell centre in the height
  /// band within the search radius (0 when inside); +Inf when none.
  double distance = std::numeric_limits<double>::infinity();
  Eigen::Vector3d nearest{0.0, 0.0, 0.0};  ///< that cell's centre (valid when distance finite)
};

class ObstacleGrid {
 public:
  explicit ObstacleGrid(const ObstacleGridParams& params = {});
  ~ObstacleGrid();
  ObstacleGrid(ObstacleGrid&&) noexcept;
  ObstacleGrid& operator=(ObstacleGrid&&) noexcept;
  ObstacleGrid(const ObstacleGrid&) = delete;
  ObstacleGrid& operator=(const ObstacleGrid&) = delete;

  const ObstacleGridParams& params() const { return params_; }

  /// Inserts one frame of points (map frame) seen from `origin` (sensor origin, map frame).
  /// `ground` = (a, b, c, d): the ground plane a x + b y + c z + d = 0 in the map frame with
  /// (a, b, c) the unit normal pointing up (default z = 0). Points beyond max_range carve free
  /// space up to max_range only (pass laser no-returns as points at range_max to clear them);
  /// ground points carve free space; points above max_height or non-finite are ignored.
  void insert(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& origin,
              const Eigen::Vector4d& ground = Eigen::Vector4d(0.0, 0.0, 1.0, 0.0));

  /// Tells the grid where the tractor is; runs the rolling-window clean-up when it has moved
  /// window_update_distance since the last one (or on the first call). Returns deleted leaves.
  std::size_t setTractorPosition(const Eigen::Vector2d& xy);
  /// Deletes now every subtree whose cell lies entirely farther than window_radius from `xy`
  /// (horizontally) and every leaf whose centre does.
  std::size_t clearOutside(const Eigen::Vector2d& xy);

  /// Centres of the occupied cells (finest resolution; pruned leaves are expanded), for rviz.
  std::vector<Eigen::Vector3d> occupiedCentres() const;

  /// True when an occupied cell of the column containing (x, y) has its centre in
  /// [z_min, z_max].
  bool isOccupied(double x, double y, double z_min, double z_max) const;

  /// Collision of the footprint at base_link pose (x, y, yaw) and the nearest obstacle within
  /// `radius` of the rectangle.
  CollisionResult queryFootprint(const Footprint& fp, double x, double y, double yaw,
                                 double radius) const;

  /// Clearance of the straight segment a -> b swept by a rectangle of half width `half_width`
  /// (the tractor driving it), height band [z_min, z_max].
  CollisionResult querySegment(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                               double half_width, double z_min, double z_max, double radius) const;

  /// State of the finest cell containing p (unknown: never observed or outside the window).
  CellState cellState(const Eigen::Vector3d& p) const;

  std::size_t leafCount() const;
  std::size_t memoryBytes() const;
  /// The underlying octree (read-only; tree type "OcTree", same node data as octomap::OcTree),
  /// e.g. for octomap_msgs conversion in a nodelet.
  const octomap::AbstractOccupancyOcTree& tree() const;

 private:
  ObstacleGridParams params_;
  std::unique_ptr<WindowOcTree> tree_;
  bool window_initialised_ = false;
  Eigen::Vector2d last_cleanup_{0.0, 0.0};
};

}  // namespace orchard_semantic
