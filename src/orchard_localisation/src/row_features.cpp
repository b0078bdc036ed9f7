#include "orchard_localisation/row_features.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_line.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

namespace orchard_localisation {

using orchard_common::Point2;

namespace {

Point2 rotate(double yaw, const Point2& p) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * p.x() - s * p.y(), s * p.x() + c * p.y()};
}

// Heading minus line direction folded to (-pi/2, pi/2] (as orchard_map::queryLine).
double foldHalfPi(double a) {
  a = orchard_common::wrapAngle(a);
  if (a > M_PI / 2.0) a -= M_PI;
  if (a <= -M_PI / 2.0) a += M_PI;
  return a;
}

// a x b of two plane vectors: the signed distance of b from the line along unit a, + = left.
double cross(const Point2& a, const Point2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Least-squares line through n samples (along-line positions s, scatter sigma^2 about the
// line): the variance of its offset at along-position s0 and of its direction.
struct LineVariance {
  double lateral = 0.0;  ///< m^2
  double heading = 0.0;  ///< rad^2
};

LineVariance lineFitVariance(double sigma2, double n, double s0, double s_mean, double sxx) {
  return {sigma2 * (1.0 / n + (s0 - s_mean) * (s0 - s_mean) / sxx), sigma2 / sxx};
}

void check(bool ok, const char* field, double value) {
  if (ok) return;
  std::ostringstream os;
  os << "RowFeatureParams: invalid " << field << " = " << value;
  throw std::invalid_argument(os.str());
}

// The returns of one tree are one object: where the fitted band lies inside a tree's cloud
// of returns (canopy at the scan height) moves the line for every return of that tree at
// once. Each return of the group goes to its nearest planting position (k * tree_spacing
// along the row from its start; missing trees and positions just past the ends count as
// positions of their own); `variance` is the pooled within-tree variance of
// the returns' perpendicular offsets from the fitted line, each tree's from the median
// absolute deviation (1.4826 MAD: a few stray returns near a trunk do not widen it), and
// the trees' along-row positions give `mean` and `sxx` (their spread).
struct TreeScatter {
  std::size_t trees = 0;
  double variance = 0.0;  ///< m^2
  double mean = 0.0;      ///< m, along the row from its start
  double sxx = 0.0;       ///< m^2
};

double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

TreeScatter treeScatter(const std::vector<Point2>& group, const Point2& R, const Point2& c,
                        const Point2& u, const orchard_map::Row& row) {
  std::map<long, std::vector<double>> trees;  // perpendicular offsets per mapped tree
  const Point2 u_map = row.direction();
  for (const Point2& q : group) {
    const Point2 rel = (q - R) - c;
    trees[std::lround((q - row.start).dot(u_map) / row.tree_spacing)].push_back(cross(u, rel));
  }
  TreeScatter out;
  out.trees = trees.size();
  if (trees.empty()) return out;
  double ss_within = 0.0;
  std::size_t dof = 0;
  for (auto& [k, e] : trees) {
    out.mean += static_cast<double>(k) * row.tree_spacing;
    if (e.size() < 3) continue;  // no scale from one or two returns
    const double m = median(e);
    for (double& x : e) x = std::abs(x - m);
    const double sd = 1.4826 * median(e);
    ss_within += static_cast<double>(e.size() - 1) * sd * sd;
    dof += e.size() - 1;
  }
  out.mean /= static_cast<double>(trees.size());
  for (const auto& kv : trees) {
    const double d = static_cast<double>(kv.first) * row.tree_spacing - out.mean;
    out.sxx += d * d;
  }
  out.variance = dof > 0 ? ss_within / static_cast<double>(dof) : 0.0;
  return out;
}

// The valid returns of a scan in base_link, with their beams and ranges.
struct Return {
  Point2 p;
  std::size_t beam = 0;
  double range = 0.0;
};

bool validRange(const LaserScan2D& scan, double r) {
  return std::isfinite(r) && r >= scan.range_min && r < scan.range_max;
}

std::vector<Return> scanReturns(const LaserScan2D& scan, const Pose2D& mount) {
  std::vector<Return> out;
  out.reserve(scan.ranges.size());
  const Point2 t(mount.x, mount.y);
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    const double r = scan.ranges[i];
    if (!validRange(scan, r)) continue;
    const double a = scan.angle_min + static_cast<double>(i) * scan.angle_increment;
    out.push_back({t + rotate(mount.yaw, Point2(r * std::cos(a), r * std::sin(a))), i, r});
  }
  return out;
}

// The trees of fitted row j seen whole (TreeBearing): the row's returns `group` (indices
// into `returns` and `points_map`, the same returns in the map frame) by nearest planting
// position, each position's extent along the row
// clear of the row's other returns by tree_clearance, and its outermost beams' neighbours
// empty or farther than them.
void treeBearings(const LaserScan2D& scan, const Pose2D& mount, const Pose2D& estimate,
                  const orchard_map::Row& row, std::size_t j, const std::vector<Return>& returns,
                  const std::vector<Point2>& points_map, const std::vector<std::size_t>& group,
                  const Point2& R, const RowFeatureParams& params, std::vector<TreeBearing>& out) {
  struct Silhouette {
    std::size_t first = std::numeric_limits<std::size_t>::max(), last = 0, n = 0;
    double along_min = std::numeric_limits<double>::infinity(), along_max = -along_min;
    double range = std::numeric_limits<double>::infinity();
  };
  // Crowns at the scan height: their fringes thin out at random (the edge beams of a leafy
  // crown miss it by one to three beams) and porous neighbours hide part of each other seen
  // obliquely, so neither the edges nor the hits' mean bearing give the centre to a known
  // accuracy (measured on simulated crowns: errors of 5-10 x the edge quantisation). Trunks
  // only.
  if (!(params.scan_height < row.canopy_bottom) && !(params.scan_height > row.canopy_top)) return;
  const Point2 u = row.direction();
  std::map<long, Silhouette> trees;
  std::vector<double> along(group.size());
  for (std::size_t g = 0; g < group.size(); ++g) {
    const Return& ret = returns[group[g]];
    along[g] = (points_map[group[g]] - row.start).dot(u);
    Silhouette& t = trees[std::lround(along[g] / row.tree_spacing)];
    t.first = std::min(t.first, ret.beam);
    t.last = std::max(t.last, ret.beam);
    ++t.n;
    t.along_min = std::min(t.along_min, along[g]);
    t.along_max = std::max(t.along_max, along[g]);
    t.range = std::min(t.range, ret.range);
  }
  std::vector<double> sorted = along;
  std::sort(sorted.begin(), sorted.end());
  // Returns of the row in (a, b) (open interval).
  auto anyWithin = [&sorted](double a, double b) {
    const auto it = std::upper_bound(sorted.begin(), sorted.end(), a);
    return it != sorted.end() && *it < b;
  };
  const double inc = scan.angle_increment;
  const Point2 laser = R + rotate(estimate.yaw, Point2(mount.x, mount.y));
  const int positions = row.plantingPositions();
  for (const auto& [k, t] : trees) {
    const std::size_t n = t.n;
    if (k < 0 || k >= positions || n < params.tree_min_returns) continue;
    if (std::binary_search(row.missing_trees.begin(), row.missing_trees.end(), static_cast<int>(k)))
      continue;  // returns where the map has no tree: not a tree of the map
    if (t.first == 0 || t.last + 1 >= scan.ranges.size()) continue;  // cut by the fan's edge
    if (anyWithin(t.along_min - params.tree_clearance, t.along_min) ||
        anyWithin(t.along_max, t.along_max + params.tree_clearance))
      continue;
    // An edge is the tree's own when the beam just outside it passes the tree: no return,
    // or a return behind the edge's.
    auto passes = [&scan](std::size_t outside, std::size_t edge) {
      const double r = scan.ranges[outside];
      return !validRange(scan, r) || r > scan.ranges[edge];
    };
    if (!passes(t.first - 1, t.first) || !passes(t.last + 1, t.last)) continue;
    // A solid silhouette: every beam between the edges hits the trunk, and its centre lies
    // midway between the edges, each known to within a beam.
    if (t.last - t.first + 1 != n) continue;
    // ... as wide as the mapped trunk at that range (to within tree_width_tolerance and an
    // edge beam each side): where the plane rises into the crowns (a pitched tractor, a
    // slope) a crown's fringe or a branch is no trunk.
    const double width = static_cast<double>(t.last - t.first) * inc;
    const double centre = t.range + row.trunk_radius;
    const auto angular = [centre](double radius) {
      return 2.0 * std::asin(std::min(1.0, radius / centre));
    };
    if (width > angular((1.0 + params.tree_width_tolerance) * row.trunk_radius) + 2.0 * inc ||
        width < angular((1.0 - params.tree_width_tolerance) * row.trunk_radius) - 2.0 * inc)
      continue;
    const double bearing = scan.angle_min + 0.5 * static_cast<double>(t.first + t.last) * inc;
    const double variance = inc * inc / 24.0;
    const double theta = estimate.yaw + mount.yaw + bearing;
    const Point2 ray(std::cos(theta), std::sin(theta));
    const double sin_row = cross(u, ray);
    if (std::abs(sin_row) < std::sin(params.tree_min_row_angle)) continue;
    const double reach = -cross(u, laser - row.start) / sin_row;  // laser -> row line
    if (!(reach > 0.0)) continue;
    TreeBearing b;
    b.row = j;
    b.index = static_cast<int>(k);
    b.position = row.start + (static_cast<double>(k) * row.tree_spacing) * u;
    b.returns = n;
    b.bearing = bearing;
    b.range = t.range;
    b.bearing_variance = variance;
    b.reach = reach;
    b.sin_row = std::abs(sin_row);
    b.along_error =
        (laser + reach * ray - row.start).dot(u) - static_cast<double>(k) * row.tree_spacing;
    // Which planting position the trunk is: the nearest one to where the estimate puts it,
    // unambiguous only well inside half a spacing.
    if (std::abs(b.along_error) > params.tree_max_along_error * row.tree_spacing) continue;
    out.push_back(b);
  }
}

}  // namespace

std::vector<Point2> scanToBase(const LaserScan2D& scan, const Pose2D& mount) {
  std::vector<Point2> out;
  for (const Return& r : scanReturns(scan, mount)) out.push_back(r.p);
  return out;
}

RowFeatures extractRowFeatures(const LaserScan2D& scan, const Pose2D& mount, const Pose2D& estimate,
                               const orchard_map::OrchardMap& map, const RowFeatureParams& params) {
  check(params.group_distance > 0.0 && std::isfinite(params.group_distance), "group_distance",
        params.group_distance);
  check(params.min_points >= 3, "min_points", static_cast<double>(params.min_points));
  check(params.ransac_threshold > 0.0 && std::isfinite(params.ransac_threshold), "ransac_threshold",
        params.ransac_threshold);
  check(params.ransac_iterations > 0, "ransac_iterations", params.ransac_iterations);
  check(params.min_extent >= 0.0, "min_extent", params.min_extent);
  check(params.min_trees >= 1, "min_trees", static_cast<double>(params.min_trees));
  check(params.max_angle > 0.0 && params.max_angle <= M_PI / 2.0, "max_angle", params.max_angle);
  check(params.tree_min_returns >= 1, "tree_min_returns",
        static_cast<double>(params.tree_min_returns));
  check(params.tree_clearance >= 0.0 && std::isfinite(params.tree_clearance), "tree_clearance",
        params.tree_clearance);
  check(params.tree_min_row_angle >= 0.0 && params.tree_min_row_angle < M_PI / 2.0,
        "tree_min_row_angle", params.tree_min_row_angle);
  check(params.tree_width_tolerance >= 0.0 && params.tree_width_tolerance < 1.0,
        "tree_width_tolerance", params.tree_width_tolerance);
  check(params.tree_max_along_error > 0.0 && params.tree_max_along_error <= 0.5,
        "tree_max_along_error", params.tree_max_along_error);
  check(params.surface_offset_factor >= 0.0 && params.surface_offset_factor <= 1.0,
        "surface_offset_factor", params.surface_offset_factor);

  RowFeatures result;
  const Point2 R(estimate.x, estimate.y);
  // q_i = A_gb p_i + R.
  const std::vector<Return> returns = scanReturns(scan, mount);
  for (const Return& r : returns) result.points_map.push_back(R + rotate(estimate.yaw, r.p));
  result.valid_returns = result.points_map.size();

  const auto& rows = map.rows();
  // Q_j: each return goes to the nearest row segment, if closer than D.
  std::vector<std::vector<Point2>> groups(rows.size());
  std::vector<std::vector<std::size_t>> group_returns(rows.size());
  for (std::size_t i = 0; i < result.points_map.size(); ++i) {
    const Point2& q = result.points_map[i];
    double best = params.group_distance;
    std::size_t best_j = rows.size();
    for (std::size_t j = 0; j < rows.size(); ++j) {
      const double d = orchard_common::distanceToSegment(q, rows[j].start, rows[j].end);
      if (d < best) {
        best = d;
        best_j = j;
      }
    }
    if (best_j < rows.size()) {
      groups[best_j].push_back(q);
      group_returns[best_j].push_back(i);
    }
  }

  for (std::size_t j = 0; j < rows.size(); ++j) {
    const auto& Q = groups[j];
    if (Q.size() < params.min_points) continue;
    const orchard_map::Row& row = rows[j];
    const Point2 u_map = row.direction();
    if (!std::isfinite(u_map.x()) || !std::isfinite(u_map.y())) continue;

    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    cloud->reserve(Q.size());
    for (const Point2& q : Q)
      cloud->push_back(pcl::PointXYZ(static_cast<float>(q.x() - R.x()),
                                     static_cast<float>(q.y() - R.y()), 0.0f));
    // Coordinates relative to R keep float precision in UTM-sized maps. PCL's models and
    // RANSAC seed their generators with a fixed value (random = false): deterministic.
    pcl::SampleConsensusModelLine<pcl::PointXYZ>::Ptr model(
        new pcl::SampleConsensusModelLine<pcl::PointXYZ>(cloud, false));
    pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, params.ransac_threshold);
    ransac.setMaxIterations(params.ransac_iterations);
    if (!ransac.computeModel()) continue;
    pcl::Indices inliers;
    ransac.getInliers(inliers);
    if (inliers.size() < params.min_points) continue;
    Eigen::VectorXf coeffs, refined;
    ransac.getModelCoefficients(coeffs);
    model->optimizeModelCoefficients(inliers, coeffs, refined);  // least squares on inliers
    if (refined.size() != 6) continue;

    const Point2 c(refined[0], refined[1]);  // relative to R
    Point2 u(refined[3], refined[4]);
    if (u.norm() < 1e-6) continue;
    u.normalize();
    if (u.dot(u_map) < 0.0) u = -u;  // orient like the mapped row
    const double dphi = std::atan2(cross(u_map, u), u_map.dot(u));
    if (std::abs(dphi) > params.max_angle) continue;

    // Along-line coordinates and perpendicular residuals of the inliers.
    const std::size_t n = inliers.size();
    double s_mean = 0.0, s_min = std::numeric_limits<double>::infinity();
    double s_max = -s_min, ss_res = 0.0;
    std::vector<double> s(n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto& pt = (*cloud)[static_cast<std::size_t>(inliers[k])];
      const Point2 rel = Point2(pt.x, pt.y) - c;
      s[k] = rel.dot(u);
      const double e = cross(u, rel);
      ss_res += e * e;
      s_mean += s[k];
      s_min = std::min(s_min, s[k]);
      s_max = std::max(s_max, s[k]);
    }
    s_mean /= static_cast<double>(n);
    if (s_max - s_min < params.min_extent) continue;
    double sxx = 0.0;
    for (double sk : s) sxx += (sk - s_mean) * (sk - s_mean);
    const double sigma2 = ss_res / static_cast<double>(n - 2);

    RowFeature f;
    f.row = j;
    f.points = Q.size();
    f.inliers = n;
    // base_link is the origin of the relative frame: its signed distance from the fitted
    // line, + = left of the (row-oriented) direction u.
    const Point2 rel0 = -c;
    const double fitted = cross(u, rel0);
    const double surface = params.surface_offset_factor * row.trunk_radius;
    f.lateral_offset = fitted + (fitted >= 0.0 ? surface : -surface);
    f.heading = foldHalfPi(estimate.yaw - std::atan2(u.y(), u.x()));
    const auto mapped = orchard_map::queryLine(row.start, row.end, R, estimate.yaw);
    f.predicted_lateral_offset = mapped.lateral_offset;
    f.predicted_heading = mapped.heading_error;
    f.lateral_innovation = f.lateral_offset - f.predicted_lateral_offset;
    f.heading_innovation = orchard_common::wrapAngle(f.heading - f.predicted_heading);
    const TreeScatter ts = treeScatter(Q, R, c, u, row);
    f.trees = ts.trees;
    if (f.trees < params.min_trees) continue;
    LineVariance var = lineFitVariance(sigma2, static_cast<double>(n), rel0.dot(u), s_mean, sxx);
    if (ts.sxx > 0.0) {
      const LineVariance by_tree = lineFitVariance(ts.variance, static_cast<double>(ts.trees),
                                                   (R - row.start).dot(u_map), ts.mean, ts.sxx);
      var.lateral = std::max(var.lateral, by_tree.lateral);
      var.heading = std::max(var.heading, by_tree.heading);
    }
    f.lateral_variance = var.lateral;
    f.heading_variance = var.heading;
    f.residual_rms = std::sqrt(ss_res / static_cast<double>(n));

    // Row-end cue: the farthest inlier ahead of the tractor in its driving direction.
    const double dir = mapped.forward ? 1.0 : -1.0;
    double far = std::numeric_limits<double>::quiet_NaN();
    double far_ahead = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const auto& pt = (*cloud)[static_cast<std::size_t>(inliers[k])];
      const Point2 q = R + Point2(pt.x, pt.y);
      const double along = (q - row.start).dot(u_map);
      const double ahead = dir * (along - mapped.along);
      if (ahead > far_ahead) {
        far_ahead = ahead;
        far = along;
      }
    }
    f.row_end_along = far;
    result.rows.push_back(f);
    treeBearings(scan, mount, estimate, row, j, returns, result.points_map, group_returns[j], R,
                 params, result.trees);
  }
  return result;
}

}  // namespace orchard_localisation
