// Obstacles the sensors see, as the set of occupied ground cells (the OctoMap grid's occupied
// voxels projected to the ground, /obstacle_grid/occupied), for the planner's ObstacleQuery.
// Cells belonging to the mapped orchard (inside a tree's canopy or trunk, or on a mapped
// structure, within `map_margin`) are dropped: the planner checks the map itself, and the
// mission must react only to what the map does not know (people, crates, fallen branches).
// ROS-free.
#pragma once

#include <cstdint>
#include <unordered_set>
#include <vector>

#include "orchard_map/orchard_map.hpp"
#include "orchard_mission/planner.hpp"

namespace orchard_mission {

struct ObstacleCellParams {
  double resolution = 0.2;  ///< m, cell size (the grid's)
  double z_min = 0.15;      ///< m above ground: lower points are ground / grass
  double z_max = 2.5;       ///< m: higher points cannot hit the tractor
  /// m around mapped canopies and structures: two grid cells (a porous canopy's edge is hit
  /// up to a cell beyond its radius, and a cell centre is half a cell off).
  double map_margin = 0.45;
  /// m around each mapped trunk (at its planting position, missing trees excepted): two grid
  /// cells, as map_margin -- the stereo cloud smears a trunk along the line of sight by its
  /// depth error (a cell 0.5 m before a row's first trunk at 8 m). Between the trunks of a
  /// row, beyond this, a point is not the row's (a picker at the tree line, a missing tree).
  double trunk_margin = 0.45;
  /// m below a mapped canopy's bottom (canopy_height[0]) that still count as canopy (hanging
  /// branches, the grid's vertical cell)
  double canopy_bottom_tolerance = 0.2;
  void validate() const;  ///< std::invalid_argument naming the field and value
};

class ObstacleCells : public ObstacleQuery {
 public:
  ObstacleCells(const orchard_map::OrchardMap& map, ObstacleCellParams params = {});
  /// Replaces the cells with these points (map frame, z above ground). Returns the number of
  /// cells kept (unmapped obstacles).
  std::size_t update(const std::vector<Eigen::Vector3d>& points);
  void clear() {
    cells_.clear();
    centres_.clear();
  }
  /// A copy without the cells within `margin` m of the footprint at `pose` (where the tractor
  /// stands: what is there is noise or gone, and a route from there must be able to start).
  ObstacleCells without(const Pose2& pose, const Footprint& footprint, double margin) const;
  /// Adds the cell containing `centre` as it is (no height or map filter): cells remembered
  /// from earlier updates. False if it is already there.
  bool insert(const Point2& centre);
  bool occupied(double x, double y) const override;
  /// Exact over the kept cells (few: only unmapped obstacles): a cell whose square comes
  /// within margin() of the footprint rectangle (its centre within the rectangle grown by half
  /// a cell and the margin).
  bool footprintCollides(const Pose2& pose, const Footprint& footprint) const override;
  /// m kept between the footprint and an obstacle cell in the collision checks (path check,
  /// avoidance planning): PassingParams::clearance(min_speed), or 0 without `passing:`.
  void setMargin(double m) { margin_ = m; }
  double margin() const { return margin_; }
  double resolution() const override { return params_.resolution; }
  /// m from the footprint at pose to the nearest cell's square (the rectangle grown by half a
  /// cell, as footprintCollides: 0 = overlap); infinity without cells.
  double clearance(const Pose2& pose, const Footprint& footprint) const;
  std::size_t size() const { return cells_.size(); }
  /// Centres of the kept cells (for rviz / tests).
  const std::vector<Point2>& centres() const { return centres_; }
  /// The point is part of the mapped orchard (+ margin): a mapped trunk, canopy or structure.
  /// Within a canopy's reach only points at or above the canopy's bottom (less
  /// canopy_bottom_tolerance) are canopy: below it, beside the trunk, a point is something else (a
  /// person's legs at a lane's edge).
  bool mapped(double x, double y, double z) const;

 private:
  std::int64_t key(double x, double y) const;
  void addKey(std::int64_t k);  ///< a new cell: its key and centre
  /// The cell centred at q overlaps the footprint at pose grown by `grow` (its square within
  /// the rectangle grown by half a cell and `grow`).
  bool touches(const Point2& q, const Pose2& pose, const Footprint& fp, double grow) const;
  const orchard_map::OrchardMap& map_;
  ObstacleCellParams params_;
  std::unordered_set<std::int64_t> cells_;
  std::vector<Point2> centres_;
  double margin_ = 0.0;
};

}  // namespace orchard_mission
