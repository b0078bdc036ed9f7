// Perception indicators of the semantic observer (SPEC.md section 4), computed per frame from
// one planar laser scan and one stereo point cloud. ROS-free; PCL stays in src/indicators.cpp.
//
// Frames:
//  - the laser scan is in the laser frame (beam i at angle_min + i * angle_increment, CCW);
//    IndicatorParams::laser_mount places the (level) laser on base_link;
//  - the stereo cloud is in base_link (x forward, y left, z up, origin on the ground under the
//    tractor reference point). The CALLER transforms it from stereo_link with tf;
//  - the pose estimate (base_link in `map`) is used only by the wall memory, which keeps the
//    laser returns of the last metres of travel in the map frame.
// Nothing here reads the a-priori map: the observer's evidence comes from perception and motion
// alone, so that the semantic supervisor can compare it with the map (SPEC.md section 4). The
// rows the row-end test and the wall profile follow are the row lines the laser detects.
//
// Indicators (IndicatorFrame::names() gives the order of values()):
//  y_gp       ground plane: cells of a 2D grid (x, y) holding a cloud point within d_max of the
//             RANSAC ground plane (pcl::SampleConsensusModelPerpendicularPlane, i.e. the PCL
//             plane model restricted to planes within plane_max_tilt of level, under
//             pcl::RandomSampleConsensus);
//  y_fs       laser free space (m^2): sum over adjacent beams of the triangle area (Heron);
//  y_o        obstacles: occupied cells of a 3D grid of laser + stereo points higher than d_max
//             above the ground plane;
//  y_ls       linear structures: y_o collapsed to 2D by summing the occupied cells along z; the
//             best RANSAC line's summed cell count (weights = column heights);
//  y_re_dist  row end: distance ahead along the detected row line (RowLines::best) to the
//             detected end (m); the laser offset when no row line is detected (nothing ahead);
//  y_re_glr   row end: log-likelihood ratio "the row ends inside the window" vs "it goes on";
//  y_gap      free corridor width (m): nearest laser return left + nearest right in a window
//             ahead (each side clamped at side_lateral_max);
//  y_sides    two-sided structure: min over left/right of the fraction of along-bins ahead that
//             hold a laser return within side_lateral_max.
//  y_re_near  row start: distance ahead along the detected row line from base_link to the near
//             edge of the first slice holding a detection of the row (laser offset + the window
//             length when none does, or no row line is detected);
//  y_re_mu    in-row detection density mu_row of the row-end test (0 when it is not valid);
//  y_side_start  the later of the two side walls' starts: max over left/right of the along
//             distance ahead of the laser to the nearest return on that side (side_window when
//             a side has none);
//  y_side_end the shorter of the two side walls: min over left/right of the along distance
//             ahead of the laser to the farthest return on that side (0 when a side has none).
//  y_wall_start, y_wall_end  (indicators WITH MEMORY, WallMemory): where the corridor of tree
//             walls on both sides starts and ends, along the tractor's axis relative to
//             base_link (the rear axle, where the labels are taken), from the laser returns of
//             the last wall_memory_distance metres of travel kept in the map frame. The fan sees
//             nothing behind the laser (1.9 m ahead of base_link), so without memory the last
//             metres of a row end look like the headland driving out and like the lane driving
//             in; with it the wall end (driving out) and start (driving in) stay measurable as
//             they pass under and behind the tractor. In a lane: start = -wall_window, end =
//             +wall_window; no walls: start = +wall_window, end = -wall_window. The axis is the
//             lane axis the laser detects (RowLines::lane: row lines on both sides, parallel),
//             oriented with the heading and held for wall_memory_distance of travel after the
//             lane was last seen, so that the profile does not swing with the tractor's yaw in a
//             headland turn; the tractor's heading when no lane was seen.
//  y_wall_edge  signed along distance from base_link to the nearest edge (start or end) of the
//             corridor: negative inside it, positive outside; -wall_window deep in a lane,
//             +wall_window with no corridor near. Direction-free: the end_of_row band (the
//             last / first metres of a row at the rear axle) is an interval of it.
//  y_lane_travel (WITH MEMORY, WallMemory): metres driven since the laser last saw a lane
//             (RowLines::lane), capped at lane_travel_max (also when none was ever seen, or
//             after a reset). A headland turn between two lanes is a few tens of metres; a farm
//             road or an open field is reached from the orchard's edge, not from a lane, and the
//             forward fan of an 8 m laser sees the same empty ground in both.
// The last four see where the tractor is relative to the row ends: inside a lane the walls
// start beside the laser (y_side_start below one tree spacing, y_re_near near the laser offset)
// and run to the window's end; driving out, y_side_end and y_re_dist shrink to 0 / the laser
// offset as the last trees pass the laser; driving in, y_side_start and y_re_near shrink as the
// first trees approach. Sides count returns with side_lateral_min <= |y| <= side_lateral_max
// (a person in the tractor's own path is not a wall). The fan sees nothing behind the laser,
// so the last metres of a row end (laser past the end driving out, or inside the row driving
// in) look like the headland / the lane: the transition model has to carry them.
// y_gap and y_sides are additions to the chapter's list: inside a lane both sides are walls of
// trees (y_sides high) and the gap is the free lane width between canopies (narrow in dense
// trees, wide in sparse trees); a headland has structure at most on one side (row ends or a
// fence), open field on none. They separate dense/sparse and lane/headland, where y_fs and y_o
// alias (a dense canopy far away and a sparse row close give similar free space).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace orchard_semantic {

/// A planar laser scan (sensor_msgs/LaserScan without the ROS type). REP-117: +Inf = no
/// return within range_max, NaN = invalid measurement.
struct PlanarScan {
  std::vector<float> ranges;
  double angle_min = -M_PI / 2.0;
  double angle_increment = M_PI / 360.0;
  double range_min = 0.0;
  double range_max = 8.0;
};

/// Planar pose: base_link in `map` (x, y, yaw).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
};

/// Level laser on base_link (the LMS-200 mount; the scan plane is horizontal).
struct LaserMount {
  double x = 1.9;
  double y = 0.0;
  double z = 0.55;
  double yaw = 0.0;
};

/// A plane in Hessian normal form: normal . p + offset = signed height of p above the plane
/// (normal unit length, pointing up: normal.z() > 0).
struct Plane {
  Eigen::Vector3f normal{0.0f, 0.0f, 1.0f};
  float offset = 0.0f;
  bool fitted = false;      ///< false: the fallback plane (too few points / no level plane)
  std::size_t inliers = 0;  ///< RANSAC inliers of the fitted plane
  float height(const Eigen::Vector3f& p) const { return normal.dot(p) + offset; }
};

/// A line in the base_link ground plane: point (closest to the base_link origin) + unit
/// direction.
struct Line2 {
  Eigen::Vector2f point{0.0f, 0.0f};
  Eigen::Vector2f direction{1.0f, 0.0f};
  bool valid = false;
  float distance(const Eigen::Vector2f& p) const {
    const Eigen::Vector2f d = p - point;
    return std::abs(d.x() * direction.y() - d.y() * direction.x());
  }
};

struct IndicatorParams {
  LaserMount laser_mount;

  // --- ground plane (y_gp) and height reference
  /// D_max (m): a point within d_max of the ground plane is ground; higher is an obstacle.
  /// 0.15 m: twice the ~5-7 cm depth noise of the stereo cloud at 5 m, below a bush or trunk.
  double d_max = 0.15;
  double plane_threshold = 0.05;        ///< m, RANSAC inlier distance (stereo depth noise)
  int plane_max_iterations = 200;       ///< RANSAC stops earlier at 99 % confidence
  double plane_max_tilt = 0.26;         ///< rad (15 deg): steeper planes are not ground
  std::size_t plane_min_inliers = 30;   ///< fewer: fall back to z = fallback_ground_height
  double fallback_ground_height = 0.0;  ///< m in base_link (base_link sits on the ground)
  double ground_cell = 0.25;            ///< m, 2D grid cell of y_gp

  // --- obstacles (y_o) and line structure (y_ls)
  double obstacle_cell = 0.2;  ///< m, 3D grid cell (x, y, height above the plane)
  double max_height = 4.0;     ///< m above the plane; higher points are ignored (sky noise)
  double max_range = 10.0;     ///< m, horizontal distance from base_link; farther ignored
  int line_iterations = 200;   ///< RANSAC hypotheses (2 cells each)
  /// Inlier distance of a cell centre to the line, in cells: a straight structure quantised
  /// into the grid has its cell centres within sqrt(2)/2 = 0.71 cell of the line (45 deg);
  /// 0.75 keeps them all while excluding the neighbouring row of cells (1 cell off).
  double line_threshold_cells = 0.75;

  // --- row lines the laser detects (RowLines), followed by y_re and the wall axis
  /// m, RANSAC inlier distance of a return to a row line: the near surface of a row's trunks
  /// and canopies at the laser's height is rough by about a trunk diameter plus the canopy's
  /// relief; 0.25 m holds both without taking in the next row (4-6 m away).
  double row_line_threshold = 0.25;
  int row_line_iterations = 100;         ///< RANSAC hypotheses per side (PCL stops earlier)
  std::size_t row_line_min_inliers = 8;  ///< fewer inliers: no row line on that side
  /// m, the inliers must span at least this along the line: two trees of the sparsest rows
  /// (3.5 m apart) do; a person, a crate or one bush beside the tractor does not.
  double row_line_min_length = 3.0;
  /// rad: a row line more than this off the tractor's axis is not a row it drives along (the
  /// row ends a headland turn passes); 35 deg keeps the lanes while entering and leaving them.
  double row_line_max_angle = 0.6;
  /// rad: the left and right row lines are a lane when they are parallel within this.
  double lane_parallel = 0.15;

  // --- row end (y_re)
  double slice_length = 0.16;  ///< m (SPEC)
  /// m: a laser return within this of the detected row line counts as a detection of the row
  /// (twice row_line_threshold: the returns of the row's farther trees scatter more).
  double row_band = 0.5;
  /// Floor of the in-row detection density mu_row (fraction of beams): below it the view
  /// ahead is taken as treeless.
  double row_mu_min = 0.02;
  /// The GLR reference level as a fraction of mu_row: 0.5 is the log-likelihood ratio of a
  /// mean change mu_row -> 0 (derivation in src/indicators.cpp); 1.0 is SPEC's literal form.
  double glr_reference_fraction = 0.5;

  // --- corridor (y_gap, y_sides)
  double side_window = 6.0;       ///< m ahead of the laser (x in base_link from the laser on)
  double side_lateral_max = 4.0;  ///< m, lateral search distance per side
  /// m, along-bins of y_sides: longer than the tree spacing of dense rows (1.25-1.5 m), so
  /// every bin beside a planted row holds a trunk; sparse rows (3 m, gaps) fill fewer.
  double side_bin = 2.0;
  /// m, returns nearer than this to the tractor's centre line are not side walls (y_side_start,
  /// y_side_end): half the tractor width (about 0.6 m); anything there is in the own path.
  double side_lateral_min = 0.6;

  // --- wall memory (y_wall_start, y_wall_end; WallMemory)
  /// m, lateral band of a side wall (from side_lateral_min): a lane's canopy walls stand
  /// 1.1-1.7 m beside the centre line (dense / sparse rows, 4.5-5 m apart), and up to 3.75 m in
  /// the 7.5 m lanes between two blocks; a corridor needs walls on BOTH sides, so the row ends
  /// a headland passes by (on one side) do not make one.
  double wall_lateral_max = 4.0;
  double wall_bin = 0.25;  ///< m, along-bins of the wall profile
  /// m: the reported start and end are clipped to [-wall_window, +wall_window] of base_link (the
  /// profile itself reaches wall_gap_fill farther on both ends); the laser sees 9.9 m ahead of
  /// base_link, and the walls farther than 6 m ahead at grazing incidence only.
  double wall_window = 6.0;
  /// m: a hole in one side's wall shorter than this, with wall on both of its ends, is closed
  /// (missing trees: two missing in a 3 m sparse row leave 7.4 m between canopies).
  double wall_gap_fill = 8.0;
  double wall_memory_distance = 25.0;  ///< m of travel a remembered return is kept
  double wall_memory_time = 600.0;     ///< s a remembered return is kept at most (standing still)
  double wall_cell = 0.2;              ///< m, cells of the remembered returns (map frame)
  /// m, the cap of y_lane_travel: longer than a headland turn with skipped rows (two turning
  /// radii, the lanes skipped and the lead-ins: 20-40 m) and a transit between two blocks.
  double lane_travel_max = 60.0;

  /// Throws std::invalid_argument naming the field and value.
  void validate() const;
};

/// The row lines the laser detects on the left (y > 0) and the right of the tractor, in
/// base_link, directions oriented forward (+x). Map-free.
struct RowLines {
  Line2 left, right;
  std::size_t left_inliers = 0, right_inliers = 0;
  /// The side with more inliers (the left on a tie); nullptr when neither is valid.
  const Line2* best() const;
  /// Both sides valid and parallel within lane_parallel: the tractor is in (or entering) a lane.
  bool lane = false;
  /// base_link angle of the lane axis (mean of both directions); NaN without a lane.
  double lane_angle = std::numeric_limits<double>::quiet_NaN();
};

/// The row-end detector's details.
struct RowEnd {
  bool valid = false;      ///< a row line and observed slices exist
  double distance = 0.0;   ///< m ahead of base_link along the row to the detected end
  double statistic = 0.0;  ///< GLR: max_k g_k - g_last (>= 0)
  /// m ahead of base_link along the row to the near edge of the first slice with a detection
  /// (the window's far end when there is none)
  double nearest = 0.0;
  double mu_row = 0.0;             ///< in-row detection density used
  std::vector<double> density;     ///< rho per slice (NaN: slice not observed)
  std::vector<std::size_t> looks;  ///< beams observing each slice
};

/// Everything computed for one frame.
struct IndicatorFrame {
  double y_gp = 0.0;
  double y_fs = 0.0;
  double y_o = 0.0;
  double y_ls = 0.0;
  double y_re_dist = 0.0;
  double y_re_glr = 0.0;
  double y_gap = 0.0;
  double y_sides = 0.0;
  double y_re_near = 0.0;
  double y_re_mu = 0.0;
  double y_side_start = 0.0;
  double y_side_end = 0.0;
  double y_wall_start = 0.0;  ///< 0 without a WallMemory
  double y_wall_end = 0.0;
  double y_wall_edge = 0.0;
  double y_lane_travel = 0.0;  ///< 0 without a WallMemory

  Plane ground;   ///< in base_link
  Line2 line;     ///< the y_ls line in base_link
  RowLines rows;  ///< the row lines the laser detects
  RowEnd row_end;

  /// {"y_gp", "y_fs", "y_o", "y_ls", "y_re_dist", "y_re_glr", "y_gap", "y_sides", "y_re_near",
  /// "y_re_mu", "y_side_start", "y_side_end", "y_wall_start", "y_wall_end", "y_wall_edge",
  /// "y_lane_travel"} (new indicators are appended: models select their features by name).
  static const std::vector<std::string>& names();
  /// Values in the order of names().
  std::vector<double> values() const;
};

// ------------------------------------------------------------------ the single indicators

/// y_fs: sum of the triangle areas (Heron's formula, in the numerically stable ordering) of
/// adjacent beams. +Inf and ranges >= range_max are clamped to range_max (the scanner saw free
/// space at least that far); NaN or < range_min beams are invalid and the two triangles touching
/// them are left out. Requires 0 < angle_increment < pi.
double laserFreeSpace(const PlanarScan& scan);

/// RANSAC ground plane of a base_link cloud; the fallback plane z = fallback_ground_height
/// (fitted = false) when there are fewer than plane_min_inliers inliers.
Plane fitGroundPlane(const std::vector<Eigen::Vector3f>& cloud, const IndicatorParams& p);

/// y_gp: number of ground_cell x ground_cell cells (x, y) holding a point within d_max of plane.
std::size_t groundPlaneCells(const std::vector<Eigen::Vector3f>& cloud, const Plane& plane,
                             const IndicatorParams& p);

/// Valid laser returns (range_min <= r < range_max, finite) in base_link.
std::vector<Eigen::Vector3f> laserPoints(const PlanarScan& scan, const LaserMount& mount);

/// A column of the collapsed obstacle grid: cell (ix, iy), centre, occupied cells along z.
struct ObstacleColumn {
  int ix = 0, iy = 0;
  Eigen::Vector2f centre{0.0f, 0.0f};
  int count = 0;
};

/// y_o grid: occupied 3D cells of `points` (base_link) higher than d_max above `plane`, within
/// max_height and max_range. Returns the columns (sorted by ix, iy); occupied = sum of counts.
std::vector<ObstacleColumn> obstacleColumns(const std::vector<Eigen::Vector3f>& points,
                                            const Plane& plane, const IndicatorParams& p);

/// y_ls: RANSAC line over the column centres, scored by the summed counts of the columns within
/// line_threshold_cells of it (PCL SampleConsensusModelLine draws the hypotheses and gives the
/// distances; the weighted score is ours). `score` = the best summed count (0 with < 2 columns).
Line2 fitLineStructure(const std::vector<ObstacleColumn>& columns, const IndicatorParams& p,
                       double& score);

/// Row lines from the laser returns (base_link): on each side, the RANSAC line of PCL's
/// SampleConsensusModelLine (fixed seed) over the returns with side_lateral_min <= |y| <=
/// wall_lateral_max ahead of base_link, refined by least squares on its inliers, kept when it
/// has row_line_min_inliers spanning row_line_min_length within row_line_max_angle of the axis.
RowLines detectRowLines(const std::vector<Eigen::Vector3f>& laser_base, const IndicatorParams& p);

/// y_re: row-end detection along `row` (a line in base_link, direction oriented forward), ahead
/// of the laser; returns within row_band of the line are detections of the row.
RowEnd detectRowEnd(const PlanarScan& scan, const Line2& row, const IndicatorParams& p);

/// y_gap and y_sides from the laser returns (base_link).
void corridorIndicators(const std::vector<Eigen::Vector3f>& laser_base, const IndicatorParams& p,
                        double& gap, double& sides);

/// y_side_start and y_side_end from the laser returns (base_link), see the file comment.
void sideExtent(const std::vector<Eigen::Vector3f>& laser_base, const IndicatorParams& p,
                double& start, double& end);

/// Laser returns remembered in the map frame over the last metres of travel, and the wall
/// profile along the tractor's axis they give (y_wall_start, y_wall_end; see the file comment).
/// Cells of wall_cell hold the odometer reading (travelled distance) and time of their last
/// return; older than wall_memory_distance of travel or wall_memory_time are forgotten. Memory
/// is bounded: the fan covers at most (2 range_max) x (memory distance + 2 range_max).
/// The wall corridor along an axis through base_link (see y_wall_start / _end / _edge).
struct WallExtent {
  double start = 0.0;
  double end = 0.0;
  double edge = 0.0;
  double lane_travel = 0.0;  ///< y_lane_travel
};

class WallMemory {
 public:
  explicit WallMemory(const IndicatorParams& p);
  /// Forget everything (time jump back, relocalisation).
  void reset();
  /// Adds a frame's laser returns (base_link) seen at `pose` (base_link in map) at `stamp` (s)
  /// and returns the wall corridor along the axis of yaw `axis_yaw` (map frame) through
  /// base_link. A NaN axis means none is seen now: the last axis given is held for
  /// wall_memory_distance of travel, then the pose's yaw is used. The axis is oriented with the
  /// heading (flipped by pi when it points backwards). A stamp more than 1 s before the previous
  /// one, or a pose jump of more than jump_reset m, resets the memory (and the axis) first.
  WallExtent update(double stamp, const Pose2& pose, const std::vector<Eigen::Vector3f>& laser_base,
                    double axis_yaw = std::numeric_limits<double>::quiet_NaN());
  std::size_t cells() const { return cells_.size(); }
  double odometer() const { return odometer_; }
  /// m; a larger pose step between two frames is a relocalisation, not motion.
  static constexpr double jump_reset = 3.0;

 private:
  struct Cell {
    float x, y;     ///< map frame
    double odo, t;  ///< odometer and time of the last return
  };
  IndicatorParams p_;
  std::unordered_map<std::int64_t, Cell> cells_;
  bool has_last_ = false;
  double last_t_ = 0.0;
  Pose2 last_pose_;
  double odometer_ = 0.0;
  bool seen_axis_ = false;                  ///< a lane axis was given since the last reset
  double axis_yaw_ = 0.0, axis_odo_ = 0.0;  ///< the last one, and the odometer then
};

/// All indicators of a frame, from perception alone. `cloud_base` may be empty (stereo dropout:
/// y_gp = 0, the fallback plane). `pose` (base_link in map, the localiser's) places the returns
/// in the wall memory; with `memory` (and the frame's `stamp`) the wall indicators are computed
/// and the memory updated; without, they are 0.
IndicatorFrame computeIndicators(const PlanarScan& scan,
                                 const std::vector<Eigen::Vector3f>& cloud_base, const Pose2& pose,
                                 const IndicatorParams& p, WallMemory* memory = nullptr,
                                 double stamp = 0.0);

}  // namespace orchard_semantic
