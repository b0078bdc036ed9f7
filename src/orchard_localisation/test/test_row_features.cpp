#include "orchard_localisation/row_features.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

using orchard_common::Point2;
using orchard_localisation::extractRowFeatures;
using orchard_localisation::LaserScan2D;
using orchard_localisation::Pose2D;
using orchard_localisation::RowFeatureParams;
using orchard_localisation::RowFeatures;
using orchard_map::OrchardMap;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kTrunk = 0.08;   // trunk radius in the map below
constexpr double kSpacing = 4.5;  // row to row
constexpr double kRowLength = 30.0;

// Two parallel rows along +x, 4.5 m apart, trees every 1.5 m (k = 0..20, last at x = 30).
const char* kMap = R"(name: two_rows
datum: {utm_zone: 32, hemisphere: N, easting: 700000.0, northing: 6170000.0}
rows:
  - {id: a, start: [0.0, 0.0], end: [30.0, 0.0], tree_spacing: 1.5, trunk_radius: 0.08,
     canopy_radius: 0.5, canopy_height: [0.5, 2.0]}
  - {id: b, start: [0.0, 4.5], end: [30.0, 4.5], tree_spacing: 1.5, trunk_radius: 0.08,
     canopy_radius: 0.5, canopy_height: [0.5, 2.0]}
)";

const Pose2D kMount{1.2, 0.0, 0.0};  // laser 1.2 m ahead of base_link, looking forward

// A LMS-200-like scan: 181 deg field, 0.5 deg resolution, 30 m max range.
LaserScan2D emptyScan() {
  LaserScan2D s;
  s.angle_min = -90.0 * kDeg;
  s.angle_increment = 0.5 * kDeg;
  s.range_max = 30.0;
  s.ranges.assign(361, std::numeric_limits<double>::infinity());
  return s;
}

// Sensor origin and beam direction in the map frame for base_link pose `truth`.
// The laser in the map frame for base_link pose `truth`.
Point2 laserAt(const Pose2D& truth) {
  const double c = std::cos(truth.yaw), sn = std::sin(truth.yaw);
  return {truth.x + c * kMount.x - sn * kMount.y, truth.y + sn * kMount.x + c * kMount.y};
}

void beam(const Pose2D& truth, const LaserScan2D& s, std::size_t i, Point2& o, Point2& d) {
  o = laserAt(truth);
  const double a =
      truth.yaw + kMount.yaw + s.angle_min + static_cast<double>(i) * s.angle_increment;
  d = Point2(std::cos(a), std::sin(a));
}

// Where the ray o + r d (unit d) enters and leaves the circle (centre, radius): false if it
// misses the circle's line.
bool rayCircle(const Point2& o, const Point2& d, const Point2& centre, double radius, double& r_in,
               double& r_out) {
  const Point2 m = o - centre;
  const double b = m.dot(d), disc = b * b - (m.squaredNorm() - radius * radius);
  if (disc < 0.0) return false;
  r_in = -b - std::sqrt(disc);
  r_out = -b + std::sqrt(disc);
  return true;
}

// Analytic scan: each beam's range to the nearest trunk circle (ray-circle intersection).
LaserScan2D simulate(const OrchardMap& map, const Pose2D& truth) {
  LaserScan2D s = emptyScan();
  for (std::size_t i = 0; i < s.ranges.size(); ++i) {
    Point2 o, d;
    beam(truth, s, i, o, d);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& t : map.trees()) {
      double r = 0.0, r_out = 0.0;
      if (rayCircle(o, d, t.position, kTrunk, r, r_out) && r > 0.0 && r < best) best = r;
    }
    if (best < s.range_max) s.ranges[i] = best;
  }
  return s;
}

// The true pose: between the rows, 0.3 m left of the lane centre (2.55 m left of row a),
// heading 2 deg to the left of the rows.
Pose2D truthAt(double x) { return {x, 0.5 * kSpacing + 0.3, 2.0 * kDeg}; }

const orchard_localisation::RowFeature* find(const RowFeatures& f, std::size_t row) {
  for (const auto& r : f.rows)
    if (r.row == row) return &r;
  return nullptr;
}

// Tolerances. The returns lie on the facing half of each trunk, between 0 and one trunk
// radius nearer to the tractor than the row line; the core corrects by the mean depth
// pi/4 * r of a side view. Oblique views (trunks far ahead) are shallower laterally, so the
// remaining bias lies within [-pi/4 r, (1 - pi/4) r]: we allow half a radius (the
// uncorrected bias, measured 0.05-0.06 m here, exceeds it, see SurfaceCorrection).
// The heading bias is the lateral bias varying along the seen part of the row (>= ~10 m):
// atan(kTrunk / 10 m) ~ 0.5 deg; we allow 1 deg.
constexpr double kLatTol = 0.5 * kTrunk;
constexpr double kHeadTol = 1.0 * kDeg;

void expectTruth(const RowFeatures& f, const Pose2D& truth) {
  ASSERT_EQ(f.rows.size(), 2u);
  const auto* a = find(f, 0);
  const auto* b = find(f, 1);
  ASSERT_TRUE(a && b);
  EXPECT_NEAR(a->lateral_offset, truth.y, kLatTol);
  EXPECT_NEAR(b->lateral_offset, truth.y - kSpacing, kLatTol);
  EXPECT_NEAR(a->heading, truth.yaw, kHeadTol);
  EXPECT_NEAR(b->heading, truth.yaw, kHeadTol);
  for (const auto* r : {a, b}) {
    EXPECT_GE(r->inliers, 8u);
    // Variances from residuals: positive and consistent with a fit to a few cm.
    EXPECT_GT(r->lateral_variance, 0.0);
    EXPECT_LT(std::sqrt(r->lateral_variance), kTrunk);
    EXPECT_GT(r->heading_variance, 0.0);
    EXPECT_LT(std::sqrt(r->heading_variance), kHeadTol);
  }
}

}  // namespace

TEST(RowFeatures, LateralOffsetAndHeadingFromBothRows) {
  const auto map = OrchardMap::loadString(kMap, "two_rows.yaml");
  const Pose2D truth = truthAt(8.0);
  const auto f = extractRowFeatures(simulate(map, truth), kMount, truth, map);
  EXPECT_GT(f.valid_returns, 50u);  // 64 trunk hits with this geometry
  expectTruth(f, truth);
  for (const auto& r : f.rows)
    std::printf(
        "clean: row %zu points %zu inliers %zu lat err %.4f m head err %.3f deg "
        "sd_lat %.4f sd_head %.3f deg\n",
        r.row, r.points, r.inliers, r.lateral_offset - (r.row == 0 ? truth.y : truth.y - kSpacing),
        (r.heading - truth.yaw) / kDeg, std::sqrt(r.lateral_variance),
        std::sqrt(r.heading_variance) / kDeg);
  // Correct pose estimate: innovations are the fit error only.
  for (const auto& r : f.rows) {
    EXPECT_NEAR(r.lateral_innovation, 0.0, kLatTol);
    EXPECT_NEAR(r.heading_innovation, 0.0, kHeadTol);
  }
}

TEST(RowFeatures, RobustToTwentyPercentOutliers) {
  const auto map = OrchardMap::loadString(kMap, "two_rows.yaml");
  const Pose2D truth = truthAt(8.0);
  LaserScan2D s = simulate(map, truth);
  std::size_t valid = 0;
  for (double r : s.ranges) valid += std::isfinite(r) ? 1 : 0;
  // Branches: returns replaced by points 0.2-0.9 m in front of a row (inside the grouping
  // distance D = 1 m, the hard case), on the same beam (range inverted from the point).
  // 20 % of the valid returns. Plus a person: 11 beams ahead returning at 3 m.
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> pick(0, s.ranges.size() - 1);
  std::uniform_real_distribution<double> off(0.2, 0.9);
  std::size_t outliers = 0;
  while (outliers < valid / 5) {
    const std::size_t i = pick(rng);
    if (!std::isfinite(s.ranges[i])) continue;
    Point2 o, d;
    beam(truth, s, i, o, d);
    if (std::abs(d.y()) < 0.05) continue;
    const double y_target = d.y() < 0.0 ? off(rng) : kSpacing - off(rng);
    const double r = (y_target - o.y()) / d.y();
    if (r <= 0.0 || r >= s.ranges[i]) continue;
    s.ranges[i] = r;
    ++outliers;
  }
  for (std::size_t i = 175; i < 186; ++i) s.ranges[i] = 3.0;  // person, in the lane
  const auto f = extractRowFeatures(s, kMount, truth, map);
  expectTruth(f, truth);
  // The branch returns were grouped to the rows (within D) and rejected by the consensus:
  // at least half of the 0.2 * 64 branch returns lie in the groups but not among the inliers.
  std::size_t rejected = 0;
  for (const auto& r : f.rows) rejected += r.points - r.inliers;
  EXPECT_GE(rejected, valid / 10);
  for (const auto& r : f.rows)
    std::printf(
        "outliers: row %zu points %zu inliers %zu lat %.4f (true %.4f) head %.3f deg "
        "sd_lat %.4f sd_head %.3f deg\n",
        r.row, r.points, r.inliers, r.lateral_offset, r.row == 0 ? truth.y : truth.y - kSpacing,
        r.heading / kDeg, std::sqrt(r.lateral_variance), std::sqrt(r.heading_variance) / kDeg);
}

TEST(RowFeatures, HeadlandSeesNoRows) {
  const auto map = OrchardMap::loadString(kMap, "two_rows.yaml");
  // In the headland facing away from the rows; a hedge across at x = -20 returns points,
  // none within D of a row segment.
  const Pose2D pose{-8.0, 2.0, M_PI};
  LaserScan2D s = emptyScan();
  for (std::size_t i = 0; i < s.ranges.size(); ++i) {
    Point2 o, d;
    beam(pose, s, i, o, d);
    if (d.x() < -0.1) s.ranges[i] = (-20.0 - o.x()) / d.x();
  }
  const auto f = extractRowFeatures(s, kMount, pose, map);
  EXPECT_GT(f.valid_returns, 50u);
  EXPECT_TRUE(f.rows.empty());
  // No returns at all (NaN and +Inf): no features either.
  s.ranges.assign(s.ranges.size(), std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(extractRowFeatures(s, kMount, pose, map).rows.empty());
}

TEST(RowFeatures, WrongPoseShowsInLateralInnovation) {
  const auto map = OrchardMap::loadString(kMap, "two_rows.yaml");
  const Pose2D truth = truthAt(8.0);
  Pose2D estimate = truth;
  estimate.y += 0.4;  // 0.4 m to the left: the points shift 0.4 m, still within D = 1 m
  const auto f = extractRowFeatures(simulate(map, truth), kMount, estimate, map);
  expectTruth(f, truth);  // the measurement relative to the fitted line is the true offset
  for (const auto& r : f.rows) {
    EXPECT_NEAR(r.predicted_lateral_offset - r.lateral_offset, 0.4, kLatTol);
    EXPECT_NEAR(r.lateral_innovation, -0.4, kLatTol);
    EXPECT_NEAR(r.heading_innovation, 0.0, kHeadTol);
  }
}

TEST(RowFeatures, HeadingErrorShowsInAngularInnovation) {
  const auto map = OrchardMap::loadString(kMap, "two_rows.yaml");
  const Pose2D truth = truthAt(8.0);
  Pose2D estimate = truth;
  estimate.yaw -= 3.0 * kDeg;
  const auto f = extractRowFeatures(simulate(map, truth), kMount, estimate, map);
  ASSERT_EQ(f.rows.size(), 2u);
  for (const auto& r : f.rows) {
    EXPECT_NEAR(r.heading, truth.yaw, kHeadTol);
    EXPECT_NEAR(r.heading_innovation, 3.0 * kDeg, kHeadTol);
  }
}

TEST(RowFeatures, RowEndCueAtTheLastTree) {
  const auto map = OrchardMap::loadString(kMap, "two_rows.yaml");
  const Pose2D truth = truthAt(20.0);  // the laser reaches past the row end (x = 30)
  const auto f = extractRowFeatures(simulate(map, truth), kMount, truth, map);
  ASSERT_EQ(f.rows.size(), 2u);
  for (const auto& r : f.rows) {
    // The farthest return lies on the facing side of the last trunk: within one trunk
    // radius before its centre at 30 m.
    EXPECT_NEAR(r.row_end_along, kRowLength, kTrunk) << r.row;
    EXPECT_LE(r.row_end_along, kRowLength);
  }
}

TEST(RowFeatures, InvalidParametersNameTheField) {
  const auto map = OrchardMap::loadString(kMap, "two_rows.yaml");
  RowFeatureParams p;
  p.group_distance = -1.0;
  try {
    extractRowFeatures(emptyScan(), kMount, truthAt(8.0), map, p);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("group_distance = -1"), std::string::npos) << e.what();
  }
}

TEST(RowFeatures, SurfaceCorrection) {
  // Without the trunk-surface correction the fitted line lies on the trunk faces, nearer
  // to the tractor than the row line by ~0.6-0.8 r: both rows' |offset| come out short.
  const auto map = OrchardMap::loadString(kMap, "two_rows.yaml");
  const Pose2D truth = truthAt(8.0);
  RowFeatureParams p;
  p.surface_offset_factor = 0.0;
  const auto f = extractRowFeatures(simulate(map, truth), kMount, truth, map, p);
  ASSERT_EQ(f.rows.size(), 2u);
  for (const auto& r : f.rows) {
    const double true_offset = r.row == 0 ? truth.y : truth.y - kSpacing;
    const double shortfall = std::abs(true_offset) - std::abs(r.lateral_offset);
    EXPECT_GT(shortfall, 0.5 * kTrunk) << r.row;
    EXPECT_LT(shortfall, kTrunk) << r.row;
  }
}

namespace {

// Sparse rows whose canopy reaches down to the scan plane: trees every 2.5 m, canopies of
// 0.8 m radius (gaps of 0.9 m between them), porous with extinction k (Beer-Lambert: a beam
// crossing a canopy stops at an exponentially distributed depth), opaque trunks inside.
const char* kSparseMap = R"(name: sparse_rows
datum: {utm_zone: 32, hemisphere: N, easting: 700000.0, northing: 6170000.0}
rows:
  - {id: a, start: [0.0, 0.0], end: [30.0, 0.0], tree_spacing: 2.5, trunk_radius: 0.1,
     canopy_radius: 0.8, canopy_height: [0.4, 3.0]}
  - {id: b, start: [0.0, 5.0], end: [30.0, 5.0], tree_spacing: 2.5, trunk_radius: 0.1,
     canopy_radius: 0.8, canopy_height: [0.4, 3.0]}
)";

LaserScan2D simulateCanopy(const OrchardMap& map, const Pose2D& truth, double k,
                           std::mt19937& rng) {
  LaserScan2D s = emptyScan();
  std::exponential_distribution<double> depth(k);
  for (std::size_t i = 0; i < s.ranges.size(); ++i) {
    Point2 o, d;
    beam(truth, s, i, o, d);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& t : map.trees()) {
      double a = 0.0, b = 0.0;
      if (rayCircle(o, d, t.position, t.trunk_radius, a, b) && a > 0.0) best = std::min(best, a);
      if (rayCircle(o, d, t.position, t.canopy_radius, a, b) && b > 0.0) {
        const double stop = std::max(a, 0.0) + depth(rng);
        if (stop < b) best = std::min(best, stop);
      }
    }
    if (best < s.range_max) s.ranges[i] = best;
  }
  return s;
}

}  // namespace

TEST(RowFeatures, CanopyAtScanHeightVarianceCoversTheScatter) {
  // Each tree's returns are a cloud across its canopy, and where the fitted band lies inside
  // it is one choice for all of that tree's returns: the offset's error scales with the
  // number of trees in view, not of returns. The reported variance must cover it (the
  // points-only figure, sigma^2 / n with n ~ 30 returns, is several times too small here),
  // and not be so large that the line carries no information.
  const auto map = OrchardMap::loadString(kSparseMap, "sparse_rows.yaml");
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> along(4.0, 20.0), across(-0.4, 0.4);
  double z2 = 0.0;
  int n = 0, beyond3 = 0;
  for (double k : {2.5, 0.25}) {  // summer leaves, bare winter branches
    for (int trial = 0; trial < 150; ++trial) {
      const Pose2D truth{along(rng), 2.5 + across(rng), 1.0 * kDeg};
      const auto f = extractRowFeatures(simulateCanopy(map, truth, k, rng), kMount, truth, map);
      for (const auto& r : f.rows) {
        EXPECT_GE(r.trees, 2u);
        const double true_offset = r.row == 0 ? truth.y : truth.y - 5.0;
        const double z = (r.lateral_offset - true_offset) / std::sqrt(r.lateral_variance);
        if (!std::isfinite(z)) continue;
        z2 += z * z;
        ++n;
        if (std::abs(z) > 3.0) ++beyond3;
      }
    }
  }
  ASSERT_GT(n, 300);
  const double z_rms = std::sqrt(z2 / n);
  std::printf("canopy rows: %d fits, z rms %.2f, beyond 3 sigma %.1f %%\n", n, z_rms,
              100.0 * beyond3 / n);
  // A bias (the canopy face is nearer than the trunk line) counts as error here: the
  // localiser learns the canopy depth per row class, the fit does not know it. So the
  // bound is on the tail, with a consistent Gaussian's 0.27 % beyond 3 sigma allowed to
  // grow to 2 %, and the sd at most 5x the actual scatter.
  EXPECT_LT(static_cast<double>(beyond3) / n, 0.02);
  EXPECT_GT(z_rms, 0.2);
}

TEST(RowFeatures, OneTreeIsNoLine) {
  // Returns from a single canopy span more than min_extent but define no row line.
  const auto map = OrchardMap::loadString(kSparseMap, "sparse_rows.yaml");
  const Pose2D truth{10.0, 2.5, 0.0};
  std::mt19937 rng(3);
  LaserScan2D scan = simulateCanopy(map, truth, 2.5, rng);
  // Keep only the returns of the tree at (12.5, 0) (row a, k = 5).
  const Point2 tree(12.5, 0.0);
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    if (!std::isfinite(scan.ranges[i])) continue;
    Point2 o, d;
    beam(truth, scan, i, o, d);
    if ((o + d * scan.ranges[i] - tree).norm() > 0.9) scan.ranges[i] = INFINITY;
  }
  RowFeatureParams p;
  p.min_points = 3;
  p.min_extent = 0.5;
  const auto f = extractRowFeatures(scan, kMount, truth, map, p);
  EXPECT_GT(f.valid_returns, 5u);
  EXPECT_EQ(find(f, 0), nullptr);
  p.min_trees = 1;
  EXPECT_NE(find(extractRowFeatures(scan, kMount, truth, map, p), 0), nullptr);
}

// The scan plane below the two_rows map's crowns (canopy_height [0.5, 2.0]): trunks only.
RowFeatureParams belowCrowns() {
  RowFeatureParams p;
  p.scan_height = 0.3;
  return p;
}

// An object of `radius` at `centre` added to the scan (the nearer return wins).
void addCircle(LaserScan2D& scan, const Pose2D& truth, const Point2& centre, double radius) {
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    Point2 o, d;
    beam(truth, scan, i, o, d);
    double r_in = 0.0, r_out = 0.0;
    if (rayCircle(o, d, centre, radius, r_in, r_out) && r_in > 0.0 && r_in < scan.ranges[i])
      scan.ranges[i] = r_in;
  }
}

// Trees seen whole (m6): on the analytic trunk scan every bearing points at its mapped
// trunk centre to within the edge quantisation (each edge within one beam: the midpoint
// within half a beam, 0.25 deg), whatever the estimate; an estimate shifted along the row
// shows as along_error of that shift (to the projection of the bearing's quantisation on
// the row, reach / sin * 0.25 deg).
TEST(RowFeatures, TreeBearingsPointAtTheTrunksAndShowTheAlongRowError) {
  const OrchardMap map = OrchardMap::loadString(kMap, "two_rows");
  const Pose2D truth = truthAt(8.0);
  const LaserScan2D scan = simulate(map, truth);
  for (const double shift : {0.0, 0.2, -0.3}) {
    Pose2D est = truth;
    est.x += shift;
    const RowFeatures f = extractRowFeatures(scan, kMount, est, map, belowCrowns());
    ASSERT_GE(f.trees.size(), 6u) << "shift " << shift;
    const Point2 laser = laserAt(truth);
    for (const auto& b : f.trees) {
      const Point2 d = b.position - laser;
      const double expected = std::atan2(d.y(), d.x()) - truth.yaw - kMount.yaw;
      EXPECT_NEAR(b.bearing, expected, 0.25 * kDeg + 1e-9) << "tree " << b.index;
      EXPECT_NEAR(b.along_error, shift, b.reach / b.sin_row * 0.25 * kDeg + 0.01)
          << "tree " << b.index << " row " << b.row;
      EXPECT_NEAR(b.bearing_variance, std::pow(0.5 * kDeg, 2) / 24.0, 1e-12);
      // The tree is at least tree_min_row_angle off the row, ahead of the laser.
      EXPECT_GE(b.sin_row, std::sin(RowFeatureParams().tree_min_row_angle) - 1e-12);
      EXPECT_GT(b.reach, 0.0);
    }
  }
}

// An estimate more than a quarter of the spacing (1.5 m) off along the row cannot tell which
// planting position a trunk is: no trees.
TEST(RowFeatures, TreesAreNotAssociatedBeyondAQuarterSpacing) {
  const OrchardMap map = OrchardMap::loadString(kMap, "two_rows");
  const Pose2D truth = truthAt(8.0);
  const LaserScan2D scan = simulate(map, truth);
  for (const double shift : {0.5, -0.6, 0.9}) {
    Pose2D est = truth;
    est.x += shift;
    EXPECT_TRUE(extractRowFeatures(scan, kMount, est, map, belowCrowns()).trees.empty())
        << "shift " << shift;
  }
}

// The analytic trunk scan at x = 8 m and its trees seen whole, to which a test adds an object.
struct TrunkScene {
  OrchardMap map = OrchardMap::loadString(kMap, "two_rows");
  Pose2D truth = truthAt(8.0);
  LaserScan2D scan = simulate(map, truth);
  RowFeatures clean = extractRowFeatures(scan, kMount, truth, map, belowCrowns());
  // Whether tree `t` is still seen whole in the scan as changed.
  bool stillSeen(const orchard_localisation::TreeBearing& t) const {
    const RowFeatures f = extractRowFeatures(scan, kMount, truth, map, belowCrowns());
    for (const auto& b : f.trees)
      if (b.row == t.row && b.index == t.index) return true;
    return false;
  }
};

// Something at a planting position much wider than the mapped trunk (a crown's fringe where
// the scan plane rises into the crowns, a post) is not that trunk.
TEST(RowFeatures, ReturnsWiderThanTheMappedTrunkAreNoTrunk) {
  TrunkScene sc;
  ASSERT_FALSE(sc.clean.trees.empty());
  const auto t = sc.clean.trees.back();
  addCircle(sc.scan, sc.truth, t.position, 3.0 * kTrunk);
  EXPECT_FALSE(sc.stillSeen(t)) << "a 3x trunk taken for tree " << t.index;
}

// A tree partly hidden behind a nearer one is not seen whole: its edge next to the nearer
// trunk is the nearer trunk's, so the midpoint of its beams is not its centre.
TEST(RowFeatures, OccludedTreesGiveNoBearing) {
  TrunkScene sc;
  ASSERT_FALSE(sc.clean.trees.empty());
  const auto t = sc.clean.trees.front();
  // A post just in front of the tree's right edge (seen from the laser).
  const Point2 laser = laserAt(sc.truth);
  const double right_edge = t.bearing - std::asin(kTrunk / (t.position - laser).norm());
  const double yaw = sc.truth.yaw + right_edge;
  addCircle(sc.scan, sc.truth,
            laser + 0.5 * (t.position - laser).norm() * Point2(std::cos(yaw), std::sin(yaw)), 0.03);
  EXPECT_FALSE(sc.stillSeen(t)) << "tree " << t.index << " still seen whole";
  EXPECT_GE(extractRowFeatures(sc.scan, kMount, sc.truth, sc.map, belowCrowns()).trees.size() + 1,
            sc.clean.trees.size());
}

// Crowns at the scan height give no trees, clear of each other or touching (their fringes
// thin out at random: the edges are not the crown's); below the crowns the trunks do, in the
// hedge's rows too.
TEST(RowFeatures, CrownsAtScanHeightGiveNoTrees) {
  const auto map = OrchardMap::loadString(kSparseMap, "sparse_rows.yaml");
  std::string dense = kSparseMap;
  dense.replace(dense.find("tree_spacing: 2.5"), 17, "tree_spacing: 1.5");
  dense.replace(dense.find("tree_spacing: 2.5"), 17, "tree_spacing: 1.5");
  const auto hedge = OrchardMap::loadString(dense, "hedge_rows.yaml");
  std::mt19937 rng(5);
  const Pose2D truth{10.0, 2.5, 1.0 * kDeg};
  RowFeatureParams p;
  p.scan_height = 1.0;  // within canopy_height [0.4, 3.0]
  EXPECT_TRUE(extractRowFeatures(simulateCanopy(hedge, truth, 2.5, rng), kMount, truth, hedge, p)
                  .trees.empty());
  EXPECT_TRUE(extractRowFeatures(simulateCanopy(map, truth, 2.5, rng), kMount, truth, map, p)
                  .trees.empty());
  EXPECT_TRUE(extractRowFeatures(simulateCanopy(map, truth, 0.25, rng), kMount, truth, map, p)
                  .trees.empty());
  // Below the crowns: trunks only (the analytic trunk scan of the hedge's positions).
  p.scan_height = 0.3;
  LaserScan2D trunks = emptyScan();
  for (std::size_t i = 0; i < trunks.ranges.size(); ++i) {
    Point2 o, d;
    beam(truth, trunks, i, o, d);
    for (const auto& t : hedge.trees()) {
      double a = 0.0, b = 0.0;
      if (rayCircle(o, d, t.position, t.trunk_radius, a, b) && a > 0.0 && a < trunks.ranges[i])
        trunks.ranges[i] = a;
    }
  }
  EXPECT_FALSE(extractRowFeatures(trunks, kMount, truth, hedge, p).trees.empty());
}
