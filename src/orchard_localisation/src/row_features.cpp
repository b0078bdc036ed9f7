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

}  // namespace

std::vector<Point2> scanToBase(const LaserScan2D& scan, const Pose2D& mount) {
  std::vector<Point2> out;
  out.reserve(scan.ranges.size());
  const Point2 t(mount.x, mount.y);
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    const double r = scan.ranges[i];
    if (!std::isfinite(r) || r < scan.range_min || r >= scan.range_max) continue;
    const double a = scan.angle_min + static_cast<double>(i) * scan.angle_increment;
    out.push_back(t + rotate(mount.yaw, Point2(r * std::cos(a), r * std::sin(a))));
  }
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
  check(params.surface_offset_factor >= 0.0 && params.surface_offset_factor <= 1.0,
        "surface_offset_factor", params.surface_offset_factor);

  RowFeatures result;
  const Point2 R(estimate.x, estimate.y);
  // q_i = A_gb p_i + R.
  for (const Point2& p : scanToBase(scan, mount))
    result.points_map.push_back(R + rotate(estimate.yaw, p));
  result.valid_returns = result.points_map.size();

  const auto& rows = map.rows();
  // Q_j: each return goes to the nearest row segment, if closer than D.
  std::vector<std::vector<Point2>> groups(rows.size());
  for (const Point2& q : result.points_map) {
    double best = params.group_distance;
    std::size_t best_j = rows.size();
    for (std::size_t j = 0; j < rows.size(); ++j) {
      const double d = orchard_common::distanceToSegment(q, rows[j].start, rows[j].end);
      if (d < best) {
        best = d;
        best_j = j;
      }
    }
    if (best_j < rows.size()) groups[best_j].push_back(q);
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
  }
  return result;
}

}  // namespace orchard_localisation
