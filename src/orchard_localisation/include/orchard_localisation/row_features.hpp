// Row features from the laser (SPEC.md section 3 "Row features", constraints m5-m7): the
// laser returns are transformed to the map frame with the pose estimate, grouped by
// proximity to the mapped rows, a line is fitted robustly to each group (PCL sample
// consensus, then least squares on the inliers) and expressed relative to the mapped row:
// lateral offset and heading of the tractor measured from the fitted line, and their
// innovations against what the pose estimate predicts from the mapped line.
// ROS-free; PCL stays in src/row_features.cpp.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "orchard_common/geometry.hpp"
#include "orchard_map/orchard_map.hpp"

namespace orchard_localisation {

/// A planar laser scan (sensor_msgs/LaserScan without the ROS type). Beam i has the angle
/// angle_min + i * angle_increment in the laser frame. A range that is NaN, +Inf (no
/// return), below range_min or at/above range_max is not a return.
struct LaserScan2D {
  std::vector<double> ranges;
  double angle_min = 0.0;
  double angle_increment = 0.0;
  double range_min = 0.0;
  double range_max = 80.0;
};

/// Planar pose (x, y, yaw): the laser mount on base_link, or base_link in the map frame.
struct Pose2D {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
};

struct RowFeatureParams {
  double group_distance = 1.0;     ///< D: a point belongs to row j if closer than D to its segment
  std::size_t min_points = 8;      ///< points (and inliers) a row needs to be fitted
  double ransac_threshold = 0.12;  ///< m, inlier distance to the RANSAC line (~trunk diameter)
  int ransac_iterations = 200;
  /// Minimum along-row spread of the inliers (m): one trunk alone does not define a line.
  double min_extent = 1.0;
  /// Mapped trees a fit's returns must come from: one tree alone (a canopy spans more than
  /// min_extent) does not define a line.
  std::size_t min_trees = 2;
  /// Fits whose direction differs more than this (rad) from the mapped row are rejected.
  double max_angle = 0.35;
  /// The returns lie on the facing side of the trunks, nearer to the tractor than the row
  /// line (trunk centres). The measured offset is corrected by this factor times the row's
  /// trunk radius, away from the tractor: pi/4 is the mean depth of a hit on a circle for
  /// beams spread evenly across it (E[sqrt(1 - b^2)], b uniform in [-1, 1]). 0 = none.
  double surface_offset_factor = M_PI / 4.0;
  /// Trees seen whole (TreeBearing, m6): the returns of one of the fitted row's planting
  /// positions must number at least this many, ...
  std::size_t tree_min_returns = 2;
  /// ... have no other return of the row within this distance along the row of either end
  /// (m; returns grouped to a planting position that continue into the next one are not one
  /// trunk: the grouping would be the estimate's own, not a measurement) ...
  double tree_clearance = 0.2;
  /// ... and lie at least this angle (rad) off the row line, seen from the laser: the
  /// along-row position from a bearing at angle b to the row amplifies the bearing's error
  /// by range / sin(b), and associating a tree far ahead along the row with its planting
  /// position is ambiguous there.
  double tree_min_row_angle = 0.35;
  /// ... and span the angle of the mapped trunk at its range, its radius within this
  /// fraction (trunks grow unevenly; the map gives one radius per row), plus a beam at each
  /// edge: a crown's fringe where the scan plane rises into the crowns is wider.
  double tree_width_tolerance = 0.5;
  /// A trunk is taken for the planting position nearest to where the estimate puts it only
  /// if it lies within this fraction of the spacing of it (a quarter: a trunk halfway
  /// between two positions could be either).
  double tree_max_along_error = 0.25;
  /// Height of the scan plane above the ground (m; NaN: unknown, taken as cutting every
  /// crown). Trees are seen whole only by their trunks: in rows whose crowns the plane cuts
  /// (within canopy_height) there are none.
  double scan_height = std::numeric_limits<double>::quiet_NaN();
};

/// One fitted row. Conventions as orchard_map::LineQuery: offsets are signed distances of
/// base_link from the row line, + = left of start->end; headings are the tractor heading
/// minus the row direction, folded to (-pi/2, pi/2].
struct RowFeature {
  std::size_t row = 0;        ///< index into OrchardMap::rows()
  std::size_t points = 0;     ///< returns grouped to the row (|Q_j|)
  std::size_t inliers = 0;    ///< RANSAC inliers used in the least-squares refinement
  std::size_t trees = 0;      ///< planting positions the grouped returns fall to (nearest)
  double lateral_offset = 0;  ///< measured: base_link from the FITTED line (m), corrected
                              ///< for the trunk surface (surface_offset_factor)
  double heading = 0;         ///< measured: tractor heading relative to the fitted line (rad)
  double predicted_lateral_offset = 0;  ///< base_link from the MAPPED line, pose estimate
  double predicted_heading = 0;         ///< pose-estimate heading relative to the mapped row
  double lateral_innovation = 0;        ///< lateral_offset - predicted_lateral_offset
  double heading_innovation = 0;        ///< heading - predicted_heading, wrapped
  /// Variances: the larger of two line-fit variances, each sigma^2 (1/n + (s0 - mean s)^2 /
  /// Sxx) for the offset at base_link's along-position s0 and sigma^2 / Sxx for the
  /// direction, Sxx = sum (s - mean s)^2 (least-squares line formulas):
  /// - the points' figure: s the along-line coordinates of the n inliers, sigma^2 =
  ///   sum(perpendicular residual^2) / (n - 2), as if every return were independent;
  /// - the trees' figure: the returns of one tree move together (where the band of inliers
  ///   lies inside a canopy's cloud of returns is one choice for all of them), so n is the
  ///   number of trees, s their mapped along-row positions, and sigma^2 the pooled
  ///   within-tree variance of all grouped returns' offsets from the fitted line.
  /// The points' figure holds for trunk returns, the trees' one where the canopy reaches
  /// down to the scan plane (sparse rows, few trees in view).
  double lateral_variance = 0;  ///< m^2
  double heading_variance = 0;  ///< rad^2
  double residual_rms = 0;      ///< m, RMS perpendicular residual of the inliers
  /// Row-end cue: along-row coordinate (from the mapped start, m) of the farthest inlier
  /// ahead of the tractor in its driving direction along this row (where the laser stops
  /// seeing trees); NaN when no inlier lies ahead.
  double row_end_along = 0;
};

/// A mapped tree seen whole (constraint m6, the along-row position) by its trunk: the beams
/// between its edges all hit it, the beam just outside each edge has no return or one
/// farther than the edge's (nothing nearer cuts it off), and no other return of the row lies
/// next to it along the row. The bearing midway between its edge beams then points at the
/// centre of a round trunk, whatever its radius and wherever the beams hit it. Only trees of
/// fitted rows whose crowns the scan plane does not cut (RowFeatureParams::scan_height).
struct TreeBearing {
  std::size_t row = 0;              ///< index into OrchardMap::rows()
  int index = 0;                    ///< planting position k along the row
  orchard_common::Point2 position;  ///< the mapped tree (start + k spacing, map frame)
  std::size_t returns = 0;          ///< returns of the tree
  double bearing = 0.0;             ///< rad, laser frame, at the tree's centre
  double range = 0.0;               ///< m, the tree's nearest return
  double bearing_variance = 0.0;    ///< rad^2, each edge uniform within one beam: inc^2 / 24
  double reach = 0.0;               ///< m, from the laser along the bearing to the mapped row line
  double sin_row = 0.0;             ///< |sine| of the angle between that ray and the row
  /// m: the along-row error of the estimate this bearing implies: where the ray from the
  /// estimated laser pose meets the mapped row line, minus the tree's mapped along-row
  /// position (+ = the estimate lies ahead along start->end of where the tree puts it).
  double along_error = 0.0;
};

/// The variance of a tree's bearing as a measurement (rad^2): the edge quantisation and
/// the tree's position across the line of sight, within tree_position_sigma (m) of its
/// mapped one, at the tree's range.
inline double treeBearingVariance(const TreeBearing& b, double tree_position_sigma) {
  return b.bearing_variance + std::pow(tree_position_sigma / b.range, 2);
}

struct RowFeatures {
  std::size_t valid_returns = 0;
  std::vector<orchard_common::Point2> points_map;  ///< the valid returns in the map frame
  std::vector<RowFeature> rows;                    ///< fitted rows, by row index
  std::vector<TreeBearing> trees;                  ///< trees seen whole, of fitted rows
};

/// Valid returns of the scan in base_link (mount applied).
std::vector<orchard_common::Point2> scanToBase(const LaserScan2D& scan, const Pose2D& mount);

/// The row features of one scan. Throws std::invalid_argument for invalid parameters
/// (naming the field and value). No rows in view (headland) -> empty `rows`.
RowFeatures extractRowFeatures(const LaserScan2D& scan, const Pose2D& mount, const Pose2D& estimate,
                               const orchard_map::OrchardMap& map,
                               const RowFeatureParams& params = {});

}  // namespace orchard_localisation
