#include "orchard_semantic/indicators.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_line.h>
#include <pcl/sample_consensus/sac_model_perpendicular_plane.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cstdint>
#include <sstream>
#include <stdexcept>

namespace orchard_semantic {

namespace {

void require(bool ok, const char* field, double value, const char* what) {
  if (ok) return;
  std::ostringstream os;
  os << "IndicatorParams." << field << " = " << value << ": " << what;
  throw std::invalid_argument(os.str());
}

bool finitePositive(double v) { return std::isfinite(v) && v > 0.0; }

// Packs integer cell coordinates (each within +-2^20) into one sortable key.
constexpr std::int64_t kKeyBias = std::int64_t{1} << 20;
std::int64_t packKey(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
  return ((ix + kKeyBias) << 42) | ((iy + kKeyBias) << 21) | (iz + kKeyBias);
}
int unpackX(std::int64_t k) { return static_cast<int>((k >> 42) - kKeyBias); }
int unpackY(std::int64_t k) { return static_cast<int>(((k >> 21) & ((1 << 21) - 1)) - kKeyBias); }

std::int64_t cellIndex(float v, double cell) {
  return static_cast<std::int64_t>(std::floor(static_cast<double>(v) / cell));
}

bool withinRange(const Eigen::Vector3f& q, double max_range) {
  return std::isfinite(q.x()) && std::isfinite(q.y()) && std::isfinite(q.z()) &&
         std::hypot(q.x(), q.y()) <= max_range;
}

// Area of a triangle with sides a, b, c by Heron's formula, arranged as Kahan's
// numerically stable form: with a >= b >= c, A = sqrt((a+(b+c))(c-(a-b))(c+(a-b))(a+(b-c)))/4,
// which is s(s-a)(s-b)(s-c) with s = (a+b+c)/2 expanded without cancellation.
double heron(double a, double b, double c) {
  if (a < b) std::swap(a, b);
  if (a < c) std::swap(a, c);
  if (b < c) std::swap(b, c);
  const double prod = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
  return prod > 0.0 ? 0.25 * std::sqrt(prod) : 0.0;
}

}  // namespace

void IndicatorParams::validate() const {
  require(std::isfinite(laser_mount.x) && std::isfinite(laser_mount.y) &&
              std::isfinite(laser_mount.z) && std::isfinite(laser_mount.yaw),
          "laser_mount", laser_mount.x, "must be finite");
  require(finitePositive(d_max), "d_max", d_max, "must be finite and > 0");
  require(finitePositive(plane_threshold), "plane_threshold", plane_threshold,
          "must be finite and > 0");
  require(plane_max_iterations > 0, "plane_max_iterations", plane_max_iterations, "must be > 0");
  require(std::isfinite(plane_max_tilt) && plane_max_tilt > 0.0 && plane_max_tilt < M_PI / 2.0,
          "plane_max_tilt", plane_max_tilt, "must be in (0, pi/2)");
  require(plane_min_inliers >= 3, "plane_min_inliers", static_cast<double>(plane_min_inliers),
          "must be >= 3");
  require(std::isfinite(fallback_ground_height), "fallback_ground_height", fallback_ground_height,
          "must be finite");
  require(finitePositive(ground_cell), "ground_cell", ground_cell, "must be finite and > 0");
  require(finitePositive(obstacle_cell), "obstacle_cell", obstacle_cell, "must be finite and > 0");
  require(finitePositive(max_height) && max_height > d_max, "max_height", max_height,
          "must be finite and > d_max");
  require(finitePositive(max_range) && max_range / std::min(ground_cell, obstacle_cell) < 1e6,
          "max_range", max_range, "must be finite, > 0 and < 1e6 cells");
  require(line_iterations > 0, "line_iterations", line_iterations, "must be > 0");
  require(finitePositive(line_threshold_cells), "line_threshold_cells", line_threshold_cells,
          "must be finite and > 0");
  require(finitePositive(slice_length), "slice_length", slice_length, "must be finite and > 0");
  require(finitePositive(row_line_threshold), "row_line_threshold", row_line_threshold,
          "must be finite and > 0");
  require(row_line_iterations > 0, "row_line_iterations", row_line_iterations, "must be > 0");
  require(row_line_min_inliers >= 2, "row_line_min_inliers",
          static_cast<double>(row_line_min_inliers), "must be >= 2");
  require(std::isfinite(row_line_min_length) && row_line_min_length >= 0.0, "row_line_min_length",
          row_line_min_length, "must be finite and >= 0");
  require(std::isfinite(row_line_max_angle) && row_line_max_angle > 0.0 &&
              row_line_max_angle < M_PI / 2.0,
          "row_line_max_angle", row_line_max_angle, "must be in (0, pi/2)");
  require(std::isfinite(lane_parallel) && lane_parallel > 0.0 && lane_parallel < M_PI / 2.0,
          "lane_parallel", lane_parallel, "must be in (0, pi/2)");
  require(finitePositive(row_band), "row_band", row_band, "must be finite and > 0");
  require(std::isfinite(row_mu_min) && row_mu_min > 0.0 && row_mu_min < 0.5, "row_mu_min",
          row_mu_min, "must be in (0, 0.5)");
  require(std::isfinite(glr_reference_fraction) && glr_reference_fraction > 0.0 &&
              glr_reference_fraction <= 1.0,
          "glr_reference_fraction", glr_reference_fraction, "must be in (0, 1]");
  require(finitePositive(side_window), "side_window", side_window, "must be finite and > 0");
  require(finitePositive(side_lateral_max), "side_lateral_max", side_lateral_max,
          "must be finite and > 0");
  require(finitePositive(side_bin) && side_bin <= side_window, "side_bin", side_bin,
          "must be finite, > 0 and <= side_window");
  require(std::isfinite(side_lateral_min) && side_lateral_min >= 0.0 &&
              side_lateral_min < side_lateral_max,
          "side_lateral_min", side_lateral_min, "must be finite, >= 0 and < side_lateral_max");
  require(std::isfinite(wall_lateral_max) && wall_lateral_max > side_lateral_min,
          "wall_lateral_max", wall_lateral_max, "must be finite and > side_lateral_min");
  require(finitePositive(wall_bin), "wall_bin", wall_bin, "must be finite and > 0");
  require(finitePositive(wall_window) && wall_window / wall_bin <= 10000.0, "wall_window",
          wall_window, "must be finite, > 0 and <= 10000 wall_bin");
  require(std::isfinite(wall_gap_fill) && wall_gap_fill >= 0.0, "wall_gap_fill", wall_gap_fill,
          "must be finite and >= 0");
  require(finitePositive(wall_memory_distance), "wall_memory_distance", wall_memory_distance,
          "must be finite and > 0");
  require(finitePositive(wall_memory_time), "wall_memory_time", wall_memory_time,
          "must be finite and > 0");
  require(finitePositive(wall_cell) && wall_cell <= wall_bin, "wall_cell", wall_cell,
          "must be finite, > 0 and <= wall_bin");
  require(finitePositive(lane_travel_max), "lane_travel_max", lane_travel_max,
          "must be finite and > 0");
}

const std::vector<std::string>& IndicatorFrame::names() {
  static const std::vector<std::string> kNames{
      "y_gp",         "y_fs",       "y_o",         "y_ls",         "y_re_dist",    "y_re_glr",
      "y_gap",        "y_sides",    "y_re_near",   "y_re_mu",      "y_side_start", "y_side_end",
      "y_wall_start", "y_wall_end", "y_wall_edge", "y_lane_travel"};
  return kNames;
}

std::vector<double> IndicatorFrame::values() const {
  return {y_gp,         y_fs,       y_o,         y_ls,         y_re_dist,    y_re_glr,
          y_gap,        y_sides,    y_re_near,   y_re_mu,      y_side_start, y_side_end,
          y_wall_start, y_wall_end, y_wall_edge, y_lane_travel};
}

// ------------------------------------------------------------------------------ y_fs

double laserFreeSpace(const PlanarScan& scan) {
  if (!(scan.angle_increment > 0.0 && scan.angle_increment < M_PI) ||
      !std::isfinite(scan.range_max) || scan.range_max <= 0.0) {
    std::ostringstream os;
    os << "laserFreeSpace: angle_increment = " << scan.angle_increment
       << " must be in (0, pi) and range_max = " << scan.range_max << " finite and > 0";
    throw std::invalid_argument(os.str());
  }
  // Clamped range of beam i, or a negative value for an invalid beam.
  auto range = [&](std::size_t i) -> double {
    const double r = scan.ranges[i];
    if (std::isnan(r) || r < scan.range_min) return -1.0;
    return std::min(r, scan.range_max);  // +Inf and >= range_max -> range_max
  };
  // Law of cosines for the chord between adjacent beam ends.
  const double cos_inc = std::cos(scan.angle_increment);
  double area = 0.0;
  for (std::size_t i = 0; i + 1 < scan.ranges.size(); ++i) {
    const double l0 = range(i), l1 = range(i + 1);
    if (l0 < 0.0 || l1 < 0.0) continue;
    const double d = std::sqrt(std::max(0.0, l0 * l0 + l1 * l1 - 2.0 * l0 * l1 * cos_inc));
    area += heron(l0, l1, d);
  }
  return area;
}

// ------------------------------------------------------------------------------ y_gp

Plane fitGroundPlane(const std::vector<Eigen::Vector3f>& cloud, const IndicatorParams& p) {
  Plane plane;
  plane.normal = Eigen::Vector3f::UnitZ();
  plane.offset = static_cast<float>(-p.fallback_ground_height);
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->reserve(cloud.size());
  for (const auto& q : cloud) {
    if (withinRange(q, p.max_range)) pc->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
  }
  if (pc->size() < p.plane_min_inliers) return plane;
  // The PCL plane model restricted to normals within plane_max_tilt of z; random = false
  // seeds the model's generator with a fixed value: deterministic.
  pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ>::Ptr model(
      new pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ>(pc, false));
  model->setAxis(Eigen::Vector3f::UnitZ());
  model->setEpsAngle(p.plane_max_tilt);
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, p.plane_threshold);
  ransac.setMaxIterations(p.plane_max_iterations);
  if (!ransac.computeModel()) return plane;
  pcl::Indices inliers;
  ransac.getInliers(inliers);
  if (inliers.size() < p.plane_min_inliers) return plane;
  Eigen::VectorXf coeff;
  ransac.getModelCoefficients(coeff);
  // Least-squares refinement on the inliers (PCL's optimiser: PCA of the inlier set).
  Eigen::VectorXf refined;
  model->optimizeModelCoefficients(inliers, coeff, refined);
  if (refined.size() == 4 && refined.allFinite()) {
    const float rn = refined.head<3>().norm();
    if (rn > 0.0f && std::abs(refined[2]) / rn >= std::cos(p.plane_max_tilt)) coeff = refined;
  }
  Eigen::Vector3f n(coeff[0], coeff[1], coeff[2]);
  const float norm = n.norm();
  if (!(norm > 0.0f)) return plane;
  float off = coeff[3] / norm;
  n /= norm;
  if (n.z() < 0.0f) {
    n = -n;
    off = -off;
  }
  plane.normal = n;
  plane.offset = off;
  plane.fitted = true;
  std::vector<int> final_inliers;
  model->selectWithinDistance(Eigen::Vector4f(n.x(), n.y(), n.z(), off), p.plane_threshold,
                              final_inliers);
  plane.inliers = final_inliers.size();
  return plane;
}

std::size_t groundPlaneCells(const std::vector<Eigen::Vector3f>& cloud, const Plane& plane,
                             const IndicatorParams& p) {
  std::vector<std::int64_t> keys;
  keys.reserve(cloud.size());
  for (const auto& q : cloud) {
    if (!withinRange(q, p.max_range)) continue;
    if (std::abs(plane.height(q)) > p.d_max) continue;
    keys.push_back(packKey(cellIndex(q.x(), p.ground_cell), cellIndex(q.y(), p.ground_cell), 0));
  }
  std::sort(keys.begin(), keys.end());
  return static_cast<std::size_t>(std::unique(keys.begin(), keys.end()) - keys.begin());
}

// ------------------------------------------------------------------------------ y_o, y_ls

std::vector<Eigen::Vector3f> laserPoints(const PlanarScan& scan, const LaserMount& mount) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(scan.ranges.size());
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    const double r = scan.ranges[i];
    if (!std::isfinite(r) || r < scan.range_min || r >= scan.range_max) continue;
    const double a = mount.yaw + scan.angle_min + static_cast<double>(i) * scan.angle_increment;
    out.emplace_back(static_cast<float>(mount.x + r * std::cos(a)),
                     static_cast<float>(mount.y + r * std::sin(a)), static_cast<float>(mount.z));
  }
  return out;
}

std::vector<ObstacleColumn> obstacleColumns(const std::vector<Eigen::Vector3f>& points,
                                            const Plane& plane, const IndicatorParams& p) {
  std::vector<std::int64_t> keys;
  keys.reserve(points.size());
  for (const auto& q : points) {
    if (!withinRange(q, p.max_range)) continue;
    const float h = plane.height(q);
    if (h <= p.d_max || h > p.max_height) continue;
    keys.push_back(packKey(cellIndex(q.x(), p.obstacle_cell), cellIndex(q.y(), p.obstacle_cell),
                           cellIndex(h, p.obstacle_cell)));
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<ObstacleColumn> cols;
  const float c = static_cast<float>(p.obstacle_cell);
  for (const std::int64_t k : keys) {
    const int ix = unpackX(k), iy = unpackY(k);
    if (cols.empty() || cols.back().ix != ix || cols.back().iy != iy) {
      ObstacleColumn col;
      col.ix = ix;
      col.iy = iy;
      col.centre =
          Eigen::Vector2f((static_cast<float>(ix) + 0.5f) * c, (static_cast<float>(iy) + 0.5f) * c);
      cols.push_back(col);
    }
    ++cols.back().count;
  }
  return cols;
}

namespace {

double lineScore(const std::vector<ObstacleColumn>& cols, const Line2& line, float thr) {
  double s = 0.0;
  for (const auto& c : cols) {
    if (line.distance(c.centre) <= thr) s += c.count;
  }
  return s;
}

Line2 makeLine(const Eigen::Vector2f& point, Eigen::Vector2f dir) {
  Line2 l;
  dir.normalize();
  if (dir.x() < 0.0f || (dir.x() == 0.0f && dir.y() < 0.0f)) dir = -dir;  // canonical sign
  l.direction = dir;
  l.point = point - dir * dir.dot(point);  // foot of the perpendicular from the origin
  l.valid = true;
  return l;
}

}  // namespace

Line2 fitLineStructure(const std::vector<ObstacleColumn>& columns, const IndicatorParams& p,
                       double& score) {
  score = 0.0;
  Line2 best;
  if (columns.size() < 2) return best;
  const float thr = static_cast<float>(p.line_threshold_cells * p.obstacle_cell);
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->reserve(columns.size());
  for (const auto& c : columns) pc->push_back(pcl::PointXYZ(c.centre.x(), c.centre.y(), 0.0f));
  // PCL's line model draws the 2-point hypotheses (fixed seed: random = false) and computes
  // the line; the score is the summed column count within thr, not PCL's inlier count.
  pcl::SampleConsensusModelLine<pcl::PointXYZ> model(pc, false);
  pcl::Indices sample;
  Eigen::VectorXf coeff;
  for (int it = 0; it < p.line_iterations; ++it) {
    int iterations = 0;
    model.getSamples(iterations, sample);
    if (sample.size() != 2 || !model.computeModelCoefficients(sample, coeff)) continue;
    const Line2 cand =
        makeLine(Eigen::Vector2f(coeff[0], coeff[1]), Eigen::Vector2f(coeff[3], coeff[4]));
    const double s = lineScore(columns, cand, thr);
    if (s > score) {
      score = s;
      best = cand;
    }
  }
  if (!best.valid) return best;
  // Weighted total least squares on the inlier columns (weights = counts); kept if it scores
  // at least as well.
  double w = 0.0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& c : columns) {
    if (best.distance(c.centre) > thr) continue;
    w += c.count;
    mean += c.count * c.centre.cast<double>();
  }
  mean /= w;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& c : columns) {
    if (best.distance(c.centre) > thr) continue;
    const Eigen::Vector2d d = c.centre.cast<double>() - mean;
    cov += c.count * d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  const Eigen::Vector2d dir = es.eigenvectors().col(1);
  if (es.info() == Eigen::Success && es.eigenvalues()(1) > 0.0) {
    const Line2 refined = makeLine(mean.cast<float>(), dir.cast<float>());
    const double s = lineScore(columns, refined, thr);
    if (s >= score) {
      score = s;
      best = refined;
    }
  }
  return best;
}

// ------------------------------------------------------------------------------ y_re
//
// Slices i = 0..N-1 of slice_length along the row, ahead of the laser in the driving direction
// (N = ceil(range_max / slice_length)). A beam observes one slice: a return within the row
// band is a detection in the slice of the return's along-row position; otherwise a beam whose
// ray crosses the row line within range_max without an earlier return observed the slice of the
// crossing with no detection (an earlier return outside the band is an occluder: the beam saw
// nothing of the row). rho_i = detections / looks.
//
// Change point: H_k: rho_i ~ N(mu, s_i^2) for i <= k (row), N(0, s_i^2) for i > k (after its
// end). Against "mean 0 everywhere", log L(H_k) = sum_{i<=k} [rho_i^2 - (rho_i - mu)^2]/(2 s_i^2)
// = sum_{i<=k} (mu / s_i^2)(rho_i - mu/2): the GLR sum of SPEC with reference mu/2 (SPEC writes
// (rho_i - mu_row), whose zero drift inside the row makes the argmax wander inside the row; the
// reference is glr_reference_fraction * mu, default 0.5). s_i^2 = mu (1 - mu) / looks_i, the
// binomial variance of a detection fraction, so mu / s_i^2 = looks_i / (1 - mu). mu is the mean
// of rho over the observed slices (an underestimate when the row ends inside the window, which
// keeps the argmax at the change: the drift stays positive before it and negative after),
// clamped to [row_mu_min, 1 - row_mu_min]. k = argmax (first) over k in {-1, ..., N-1}, g_{-1}=0;
// the detected end is (k + 1) slices ahead of the laser; statistic = g_k - g_{N-1} >= 0, the
// log-likelihood ratio of "the row ends at k" against "the row runs through the window".

const Line2* RowLines::best() const {
  if (left.valid && (!right.valid || left_inliers >= right_inliers)) return &left;
  return right.valid ? &right : nullptr;
}

namespace {

// One side's row line (see detectRowLines); `inliers` = its inlier count (0 if none).
Line2 sideRowLine(const std::vector<Eigen::Vector3f>& laser_base, bool left,
                  const IndicatorParams& p, std::size_t& inliers) {
  inliers = 0;
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& q : laser_base) {
    const double ay = std::abs(q.y());
    if ((q.y() >= 0.0) != left || ay < p.side_lateral_min || ay > p.wall_lateral_max) continue;
    if (!(q.x() >= 0.0)) continue;
    pc->push_back(pcl::PointXYZ(q.x(), q.y(), 0.0f));
  }
  Line2 none;
  if (pc->size() < p.row_line_min_inliers) return none;
  // PCL's line model under RANSAC (fixed seed: random = false), then its least-squares
  // refinement on the inliers.
  pcl::SampleConsensusModelLine<pcl::PointXYZ>::Ptr model(
      new pcl::SampleConsensusModelLine<pcl::PointXYZ>(pc, false));
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, p.row_line_threshold);
  ransac.setMaxIterations(p.row_line_iterations);
  if (!ransac.computeModel()) return none;
  pcl::Indices idx;
  ransac.getInliers(idx);
  Eigen::VectorXf coeff, refined;
  ransac.getModelCoefficients(coeff);
  if (idx.size() < p.row_line_min_inliers || coeff.size() != 6) return none;
  model->optimizeModelCoefficients(idx, coeff, refined);
  if (refined.size() == 6 && refined.allFinite()) coeff = refined;
  model->selectWithinDistance(coeff, p.row_line_threshold, idx);
  if (idx.size() < p.row_line_min_inliers) return none;
  Eigen::Vector2f dir(coeff[3], coeff[4]);
  if (!(dir.norm() > 0.0f)) return none;
  dir.normalize();
  if (dir.x() < 0.0f) dir = -dir;
  if (std::atan2(std::abs(dir.y()), dir.x()) > p.row_line_max_angle) return none;
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (const auto i : idx) {
    const float a = dir.dot(Eigen::Vector2f((*pc)[i].x, (*pc)[i].y));
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  if (hi - lo < p.row_line_min_length) return none;
  inliers = idx.size();
  return makeLine(Eigen::Vector2f(coeff[0], coeff[1]), dir);
}

}  // namespace

RowLines detectRowLines(const std::vector<Eigen::Vector3f>& laser_base, const IndicatorParams& p) {
  RowLines r;
  r.left = sideRowLine(laser_base, true, p, r.left_inliers);
  r.right = sideRowLine(laser_base, false, p, r.right_inliers);
  if (r.left.valid && r.right.valid) {
    const double al = std::atan2(r.left.direction.y(), r.left.direction.x());
    const double ar = std::atan2(r.right.direction.y(), r.right.direction.x());
    if (std::abs(al - ar) <= p.lane_parallel) {
      r.lane = true;
      r.lane_angle = 0.5 * (al + ar);
    }
  }
  return r;
}

RowEnd detectRowEnd(const PlanarScan& scan, const Line2& row, const IndicatorParams& p) {
  RowEnd out;
  if (!std::isfinite(scan.range_max) || scan.range_max <= 0.0 ||
      scan.range_max / p.slice_length > 1e5 || !std::isfinite(scan.angle_min) ||
      !std::isfinite(scan.angle_increment)) {
    std::ostringstream os;
    os << "detectRowEnd: scan range_max = " << scan.range_max
       << " must be finite, > 0 and at most 1e5 slices; angle_min = " << scan.angle_min
       << ", angle_increment = " << scan.angle_increment << " must be finite";
    throw std::invalid_argument(os.str());
  }
  const std::size_t n = static_cast<std::size_t>(std::ceil(scan.range_max / p.slice_length - 1e-9));
  const double laser_ahead = p.laser_mount.x;  // base_link to the laser along the axis
  out.nearest = laser_ahead + static_cast<double>(n) * p.slice_length;
  out.distance = laser_ahead;
  if (!row.valid || !row.point.allFinite() || !row.direction.allFinite() ||
      !(row.direction.norm() > 0.5f)) {
    return out;  // no row line: nothing ahead to follow
  }
  // In base_link: u is the row direction oriented forward, S a point on the row line.
  Eigen::Vector2d u = row.direction.cast<double>().normalized();
  if (u.x() < 0.0) u = -u;
  const Eigen::Vector2d S = row.point.cast<double>();
  const Eigen::Vector2d L(p.laser_mount.x, p.laser_mount.y);
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() * b.y() - a.y() * b.x();
  };
  const double hL = cross(u, L - S);
  const double sL = u.dot(L - S);  // along-row position of the laser
  std::vector<std::size_t> hits(n, 0), looks(n, 0);
  auto sliceOf = [&](const Eigen::Vector2d& X, std::size_t& idx) {
    const double q = u.dot(X - S) - sL;
    if (!(q >= 0.0)) return false;
    const double f = std::floor(q / p.slice_length);
    if (f >= static_cast<double>(n)) return false;
    idx = static_cast<std::size_t>(f);
    return true;
  };
  for (std::size_t j = 0; j < scan.ranges.size(); ++j) {
    const double r = scan.ranges[j];
    if (std::isnan(r)) continue;  // invalid measurement: observes nothing
    const bool ret = std::isfinite(r) && r >= scan.range_min && r < scan.range_max;
    const double a =
        p.laser_mount.yaw + scan.angle_min + static_cast<double>(j) * scan.angle_increment;
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    std::size_t idx = 0;
    if (ret) {
      const Eigen::Vector2d P = L + r * d;
      if (std::abs(cross(u, P - S)) <= p.row_band) {
        if (sliceOf(P, idx)) {
          ++looks[idx];
          ++hits[idx];
        }
        continue;
      }
    }
    const double c = cross(u, d);
    if (std::abs(c) < 1e-9) continue;  // parallel to the row line
    const double t = -hL / c;
    if (!(t > 0.0) || t > scan.range_max) continue;
    if (ret && r < t) continue;  // occluded before reaching the row
    if (sliceOf(L + t * d, idx)) ++looks[idx];
  }
  out.density.assign(n, std::numeric_limits<double>::quiet_NaN());
  out.looks = looks;
  const double base_to_laser = u.dot(L);  // base_link (the origin) to the laser along the row
  std::size_t first_hit = n;
  for (std::size_t i = 0; i < n && first_hit == n; ++i)
    if (hits[i] > 0) first_hit = i;
  out.nearest = base_to_laser + static_cast<double>(first_hit) * p.slice_length;
  double sum = 0.0;
  std::size_t observed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (looks[i] == 0) continue;
    out.density[i] = static_cast<double>(hits[i]) / static_cast<double>(looks[i]);
    sum += out.density[i];
    ++observed;
  }
  if (observed == 0) {
    out.distance = base_to_laser;
    return out;
  }
  const double mu =
      std::clamp(sum / static_cast<double>(observed), p.row_mu_min, 1.0 - p.row_mu_min);
  out.mu_row = mu;
  const double ref = p.glr_reference_fraction * mu;
  double g = 0.0, g_best = 0.0;
  long k_best = -1;
  for (std::size_t i = 0; i < n; ++i) {
    if (looks[i] > 0) g += static_cast<double>(looks[i]) * (out.density[i] - ref) / (1.0 - mu);
    if (g > g_best) {
      g_best = g;
      k_best = static_cast<long>(i);
    }
  }
  out.valid = true;
  out.statistic = g_best - g;
  out.distance = base_to_laser + static_cast<double>(k_best + 1) * p.slice_length;
  return out;
}

// ------------------------------------------------------------------------------ corridor

void corridorIndicators(const std::vector<Eigen::Vector3f>& laser_base, const IndicatorParams& p,
                        double& gap, double& sides) {
  const double x0 = p.laser_mount.x;
  const std::size_t nb = static_cast<std::size_t>(std::ceil(p.side_window / p.side_bin - 1e-9));
  std::vector<char> left(nb, 0), right(nb, 0);
  double lmin = p.side_lateral_max, rmin = p.side_lateral_max;
  for (const auto& q : laser_base) {
    const double dx = q.x() - x0;
    if (!(dx >= 0.0 && dx < p.side_window)) continue;
    const double y = q.y();
    if (std::abs(y) > p.side_lateral_max) continue;
    const std::size_t b = std::min(nb - 1, static_cast<std::size_t>(dx / p.side_bin));
    if (y >= 0.0) {
      lmin = std::min(lmin, y);
      left[b] = 1;
    } else {
      rmin = std::min(rmin, -y);
      right[b] = 1;
    }
  }
  gap = lmin + rmin;
  const double fl = static_cast<double>(std::count(left.begin(), left.end(), 1)) / nb;
  const double fr = static_cast<double>(std::count(right.begin(), right.end(), 1)) / nb;
  sides = std::min(fl, fr);
}

// ------------------------------------------------------------------------------ side extent

void sideExtent(const std::vector<Eigen::Vector3f>& laser_base, const IndicatorParams& p,
                double& start, double& end) {
  const double x0 = p.laser_mount.x;
  double first[2] = {p.side_window, p.side_window};
  double last[2] = {0.0, 0.0};
  for (const auto& q : laser_base) {
    const double dx = q.x() - x0;
    if (!(dx >= 0.0 && dx < p.side_window)) continue;
    const double ay = std::abs(q.y());
    if (ay < p.side_lateral_min || ay > p.side_lateral_max) continue;
    const int s = q.y() >= 0.0 ? 0 : 1;
    first[s] = std::min(first[s], dx);
    last[s] = std::max(last[s], dx);
  }
  start = std::max(first[0], first[1]);
  end = std::min(last[0], last[1]);
}

// ------------------------------------------------------------------------------ wall memory

WallMemory::WallMemory(const IndicatorParams& p) : p_(p) { p_.validate(); }

void WallMemory::reset() {
  cells_.clear();
  has_last_ = false;
  odometer_ = 0.0;
  seen_axis_ = false;
}

WallExtent WallMemory::update(double stamp, const Pose2& pose,
                              const std::vector<Eigen::Vector3f>& laser_base, double axis_yaw) {
  WallExtent none{p_.wall_window, -p_.wall_window, p_.wall_window, p_.lane_travel_max};
  if (!std::isfinite(stamp) || !std::isfinite(pose.x) || !std::isfinite(pose.y) ||
      !std::isfinite(pose.yaw)) {
    reset();
    return none;
  }
  if (has_last_) {
    const double step = std::hypot(pose.x - last_pose_.x, pose.y - last_pose_.y);
    if (stamp < last_t_ - 1.0 || step > jump_reset) {
      reset();
    } else {
      odometer_ += step;
    }
  }
  has_last_ = true;
  last_t_ = std::max(last_t_, stamp);
  last_pose_ = pose;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const double inv = 1.0 / p_.wall_cell;
  for (const auto& q : laser_base) {
    const double mx = pose.x + c * q.x() - s * q.y();
    const double my = pose.y + s * q.x() + c * q.y();
    const std::int64_t key = packKey(static_cast<std::int64_t>(std::floor(mx * inv)),
                                     static_cast<std::int64_t>(std::floor(my * inv)), 0);
    cells_[key] = Cell{static_cast<float>(mx), static_cast<float>(my), odometer_, stamp};
  }
  // the profile's axis: the one seen now, else the last one seen within the memory distance,
  // else the heading; oriented with the heading
  if (std::isfinite(axis_yaw)) {
    seen_axis_ = true;
    axis_yaw_ = axis_yaw;
    axis_odo_ = odometer_;
  }
  const double since_axis = odometer_ - axis_odo_;  // travel since the lane axis was seen
  none.lane_travel = seen_axis_ ? std::min(since_axis, p_.lane_travel_max) : p_.lane_travel_max;
  double ayaw = seen_axis_ && since_axis <= p_.wall_memory_distance ? axis_yaw_ : pose.yaw;
  if (std::cos(ayaw - pose.yaw) < 0.0) ayaw += M_PI;
  const double ca = std::cos(ayaw), sa = std::sin(ayaw);
  // The profile reaches wall_gap_fill beyond the reported window on both ends, so that the holes
  // between trunks near the window's ends are closed like any other.
  const double reach = p_.wall_window + p_.wall_gap_fill;
  const int n = static_cast<int>(std::ceil(2.0 * reach / p_.wall_bin));
  std::vector<std::uint8_t> side[2] = {std::vector<std::uint8_t>(static_cast<std::size_t>(n), 0),
                                       std::vector<std::uint8_t>(static_cast<std::size_t>(n), 0)};
  for (auto it = cells_.begin(); it != cells_.end();) {
    const Cell& k = it->second;
    if (odometer_ - k.odo > p_.wall_memory_distance || stamp - k.t > p_.wall_memory_time) {
      it = cells_.erase(it);  // forgotten
      continue;
    }
    const double dx = k.x - pose.x, dy = k.y - pose.y;
    const double along = ca * dx + sa * dy;
    const double lat = -sa * dx + ca * dy;
    ++it;
    const double al = std::abs(lat);
    if (al < p_.side_lateral_min || al > p_.wall_lateral_max) continue;
    const int b = static_cast<int>(std::floor((along + reach) / p_.wall_bin));
    if (b < 0 || b >= n) continue;
    side[lat >= 0.0 ? 0 : 1][static_cast<std::size_t>(b)] = 1;
  }
  // close the holes of each side shorter than wall_gap_fill that have wall on both ends
  const int max_hole = static_cast<int>(std::floor(p_.wall_gap_fill / p_.wall_bin + 1e-9));
  for (auto& w : side) {
    int last = -1;
    for (int b = 0; b < n; ++b) {
      if (!w[static_cast<std::size_t>(b)]) continue;
      if (last >= 0 && b - last - 1 > 0 && b - last - 1 <= max_hole) {
        for (int k = last + 1; k < b; ++k) w[static_cast<std::size_t>(k)] = 1;
      }
      last = b;
    }
  }
  // the corridor run nearest base_link (a lane's walls; a hole longer than wall_gap_fill on one
  // side splits it, and the run the tractor is in or nearest to counts)
  const int zero = static_cast<int>(std::floor(reach / p_.wall_bin));
  int best_first = -1, best_last = -1, best_dist = n + 1;
  for (int b = 0; b < n;) {
    if (!(side[0][static_cast<std::size_t>(b)] && side[1][static_cast<std::size_t>(b)])) {
      ++b;
      continue;
    }
    int e = b;
    while (e + 1 < n && side[0][static_cast<std::size_t>(e + 1)] &&
           side[1][static_cast<std::size_t>(e + 1)])
      ++e;
    const int dist = zero < b ? b - zero : (zero > e ? zero - e : 0);
    if (dist < best_dist) {
      best_dist = dist;
      best_first = b;
      best_last = e;
    }
    b = e + 1;
  }
  const double w = p_.wall_window;
  if (best_first < 0) return none;
  const double start = -reach + best_first * p_.wall_bin;
  const double stop = -reach + (best_last + 1) * p_.wall_bin;
  if (stop < -w || start > w) return none;  // the corridor is outside the window
  WallExtent out{std::max(start, -w), std::min(stop, w), 0.0, none.lane_travel};
  // A run touching the profile's reach goes on beyond it: its edge there is farther than the
  // window and the clamp reports it as -w / +w.
  if (start <= 0.0 && stop >= 0.0) {
    out.edge = -std::min(-start, stop);  // inside: minus the distance to the nearer edge
  } else {
    out.edge = start > 0.0 ? start : -stop;  // outside: + the distance to the run
  }
  out.edge = std::clamp(out.edge, -w, w);
  return out;
}

// ------------------------------------------------------------------------------ frame

IndicatorFrame computeIndicators(const PlanarScan& scan,
                                 const std::vector<Eigen::Vector3f>& cloud_base, const Pose2& pose,
                                 const IndicatorParams& p, WallMemory* memory, double stamp) {
  p.validate();
  IndicatorFrame f;
  f.y_fs = laserFreeSpace(scan);
  f.ground = fitGroundPlane(cloud_base, p);
  f.y_gp = static_cast<double>(groundPlaneCells(cloud_base, f.ground, p));
  std::vector<Eigen::Vector3f> laser = laserPoints(scan, p.laser_mount);
  std::vector<Eigen::Vector3f> all;
  all.reserve(laser.size() + cloud_base.size());
  all.insert(all.end(), laser.begin(), laser.end());
  all.insert(all.end(), cloud_base.begin(), cloud_base.end());
  const auto cols = obstacleColumns(all, f.ground, p);
  double occupied = 0.0;
  for (const auto& c : cols) occupied += c.count;
  f.y_o = occupied;
  f.line = fitLineStructure(cols, p, f.y_ls);
  f.rows = detectRowLines(laser, p);
  const Line2* row = f.rows.best();
  f.row_end = detectRowEnd(scan, row != nullptr ? *row : Line2{}, p);
  f.y_re_dist = f.row_end.distance;
  f.y_re_glr = f.row_end.statistic;
  f.y_re_near = f.row_end.nearest;
  f.y_re_mu = f.row_end.mu_row;
  corridorIndicators(laser, p, f.y_gap, f.y_sides);
  sideExtent(laser, p, f.y_side_start, f.y_side_end);
  if (memory != nullptr) {
    const double axis =
        f.rows.lane ? pose.yaw + f.rows.lane_angle : std::numeric_limits<double>::quiet_NaN();
    const WallExtent e = memory->update(stamp, pose, laser, axis);
    f.y_wall_start = e.start;
    f.y_wall_end = e.end;
    f.y_wall_edge = e.edge;
    f.y_lane_travel = e.lane_travel;
  }
  return f;
}

}  // namespace orchard_semantic
