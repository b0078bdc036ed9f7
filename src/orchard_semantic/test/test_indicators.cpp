#include "orchard_semantic/indicators.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "orchard_common/geometry.hpp"
#include "orchard_map/orchard_map.hpp"

using orchard_semantic::computeIndicators;
using orchard_semantic::detectRowEnd;
using orchard_semantic::detectRowLines;
using orchard_semantic::fitGroundPlane;
using orchard_semantic::fitLineStructure;
using orchard_semantic::groundPlaneCells;
using orchard_semantic::IndicatorFrame;
using orchard_semantic::IndicatorParams;
using orchard_semantic::laserFreeSpace;
using orchard_semantic::Line2;
using orchard_semantic::ObstacleColumn;
using orchard_semantic::obstacleColumns;
using orchard_semantic::PlanarScan;
using orchard_semantic::Plane;
using orchard_semantic::Pose2;
using orchard_semantic::RowEnd;
using orchard_semantic::RowLines;
using V3 = Eigen::Vector3f;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// LMS-200 in the chapter's configuration: 181 deg... here 361 beams at 0.5 deg over 180 deg,
// 8 m max range.
PlanarScan lmsScan(float range = static_cast<float>(kInf)) {
  PlanarScan s;
  s.angle_min = -M_PI / 2.0;
  s.angle_increment = M_PI / 360.0;
  s.range_max = 8.0;
  s.ranges.assign(361, range);
  return s;
}

// ----------------------------------------------------------------------- ray casting helpers
// Laser origin and beam direction (map frame) of beam i for base_link pose `pose`.
void beam(const Pose2& pose, const IndicatorParams& p, const PlanarScan& s, std::size_t i,
          Eigen::Vector2d& o, Eigen::Vector2d& d) {
  const double c = std::cos(pose.yaw), sn = std::sin(pose.yaw);
  o = Eigen::Vector2d(pose.x + c * p.laser_mount.x - sn * p.laser_mount.y,
                      pose.y + sn * p.laser_mount.x + c * p.laser_mount.y);
  const double a =
      pose.yaw + p.laser_mount.yaw + s.angle_min + static_cast<double>(i) * s.angle_increment;
  d = Eigen::Vector2d(std::cos(a), std::sin(a));
}

// Range of the ray (o, d) to a circle (centre, radius), +Inf if missed.
double rayCircle(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Eigen::Vector2d& c,
                 double r) {
  const Eigen::Vector2d oc = o - c;
  const double b = oc.dot(d), cc = oc.squaredNorm() - r * r;
  const double disc = b * b - cc;
  if (disc < 0.0) return kInf;
  const double t = -b - std::sqrt(disc);
  return t > 0.0 ? t : kInf;
}

// Range of the ray to the segment y = y0, x in [x0, x1] (a thin hedge along x), +Inf if missed.
double raySegmentX(const Eigen::Vector2d& o, const Eigen::Vector2d& d, double y0, double x0,
                   double x1) {
  if (std::abs(d.y()) < 1e-12) return kInf;
  const double t = (y0 - o.y()) / d.y();
  if (t <= 0.0) return kInf;
  const double x = o.x() + t * d.x();
  return (x >= x0 && x <= x1) ? t : kInf;
}

PlanarScan castScan(const Pose2& pose, const IndicatorParams& p,
                    const std::vector<Eigen::Vector2d>& trunks, double trunk_r,
                    const std::vector<std::array<double, 3>>& hedges) {
  PlanarScan s = lmsScan();
  for (std::size_t i = 0; i < s.ranges.size(); ++i) {
    Eigen::Vector2d o, d;
    beam(pose, p, s, i, o, d);
    double r = kInf;
    for (const auto& t : trunks) r = std::min(r, rayCircle(o, d, t, trunk_r));
    for (const auto& h : hedges) r = std::min(r, raySegmentX(o, d, h[0], h[1], h[2]));
    s.ranges[i] = r < s.range_max ? static_cast<float>(r) : static_cast<float>(kInf);
  }
  return s;
}

// The world line y = y0 (along +x) in base_link at `pose`: what a row line detected there is.
Line2 rowInBase(const Pose2& pose, double y0) {
  const double c = std::cos(pose.yaw), sn = std::sin(pose.yaw);
  const Eigen::Vector2d d(0.0 - pose.x, y0 - pose.y);
  Line2 l;
  l.point = Eigen::Vector2f(static_cast<float>(c * d.x() + sn * d.y()),
                            static_cast<float>(-sn * d.x() + c * d.y()));
  l.direction = Eigen::Vector2f(static_cast<float>(c), static_cast<float>(-sn));
  l.valid = true;
  return l;
}

std::vector<Eigen::Vector2d> trunksUpTo(double end) {
  std::vector<Eigen::Vector2d> t;
  for (int k = 0; 1.5 * k <= end + 1e-9; ++k) t.emplace_back(1.5 * k, 0.0);
  return t;
}

}  // namespace

// ----------------------------------------------------------------------- parameters

TEST(IndicatorParams, DefaultsValidAndErrorsNameTheField) {
  IndicatorParams p;
  EXPECT_NO_THROW(p.validate());
  p.d_max = -0.1;
  try {
    p.validate();
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("d_max = -0.1"), std::string::npos) << e.what();
  }
  p = IndicatorParams();
  p.glr_reference_fraction = 0.0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = IndicatorParams();
  p.side_bin = 10.0;  // larger than side_window
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

TEST(IndicatorFrame, NamesMatchValues) {
  IndicatorFrame f;
  f.y_gp = 1;
  f.y_fs = 2;
  f.y_o = 3;
  f.y_ls = 4;
  f.y_re_dist = 5;
  f.y_re_glr = 6;
  f.y_gap = 7;
  f.y_sides = 8;
  f.y_re_near = 9;
  f.y_re_mu = 10;
  f.y_side_start = 11;
  f.y_side_end = 12;
  f.y_wall_start = 13;
  f.y_wall_end = 14;
  f.y_wall_edge = 15;
  f.y_lane_travel = 16;
  const auto v = f.values();
  ASSERT_EQ(v.size(), IndicatorFrame::names().size());
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(v[i], static_cast<double>(i + 1));
  EXPECT_EQ(IndicatorFrame::names()[0], "y_gp");
  EXPECT_EQ(IndicatorFrame::names()[3], "y_ls");
  // Appended, never reordered: shipped models select their features by name, and the first
  // eight keep their positions.
  EXPECT_EQ(IndicatorFrame::names()[7], "y_sides");
  EXPECT_EQ(IndicatorFrame::names()[11], "y_side_end");
}

// ----------------------------------------------------------------------- y_fs

TEST(LaserFreeSpace, ConstantRangeFanIsTheChordApproximationOfTheSector) {
  const double r = 5.0;
  PlanarScan s = lmsScan(static_cast<float>(r));
  const double inc = s.angle_increment;
  // 360 triangles with two sides r and the angle inc between them: area r^2 sin(inc) / 2 each.
  const double chords = 360.0 * 0.5 * r * r * std::sin(inc);
  const double y = laserFreeSpace(s);
  EXPECT_NEAR(y, chords, 1e-9 * chords);
  // The half disc pi r^2 / 2 is larger by the factor inc / sin(inc) = 1 + inc^2/6 + ...
  const double sector = 0.5 * M_PI * r * r;
  EXPECT_NEAR(y / sector, 1.0 - inc * inc / 6.0, 1e-9);
}

TEST(LaserFreeSpace, NoReturnIsClampedAtRangeMaxAndNaNBeamsAreLeftOut) {
  PlanarScan s = lmsScan();  // all +Inf
  const double tri = 0.5 * 64.0 * std::sin(s.angle_increment);
  EXPECT_NEAR(laserFreeSpace(s), 360.0 * tri, 1e-9 * 360.0 * tri);
  s.ranges[100] = 20.0f;  // beyond range_max: clamped too
  EXPECT_NEAR(laserFreeSpace(s), 360.0 * tri, 1e-9 * 360.0 * tri);
  s.ranges[200] = std::numeric_limits<float>::quiet_NaN();  // removes its two triangles
  EXPECT_NEAR(laserFreeSpace(s), 358.0 * tri, 1e-9 * 358.0 * tri);
  s.angle_increment = 0.0;
  EXPECT_THROW(laserFreeSpace(s), std::invalid_argument);
}

TEST(LaserFreeSpace, WallAtKnownDistanceGivesTheTrapezoidArea) {
  // A wall x = 2 across the fan: every triangle's third side lies on the wall, so the area
  // within +-60 deg is the triangle with apex at the laser: 2 * 2 tan(60 deg) / 2 * 2.
  PlanarScan s = lmsScan();
  for (std::size_t i = 0; i < s.ranges.size(); ++i) {
    const double a = s.angle_min + static_cast<double>(i) * s.angle_increment;
    if (std::abs(a) <= M_PI / 3.0 + 1e-9)
      s.ranges[i] = static_cast<float>(2.0 / std::cos(a));
    else
      s.ranges[i] = std::numeric_limits<float>::quiet_NaN();
  }
  const double expected = 2.0 * 2.0 * std::tan(M_PI / 3.0);
  // float ranges: relative error ~1e-7 per side.
  EXPECT_NEAR(laserFreeSpace(s), expected, 1e-5 * expected);
}

// ----------------------------------------------------------------------- y_gp

TEST(GroundPlane, RecoversATiltedPlaneAmongOutliersAndCountsItsCells) {
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.01f);  // 1 cm, stereo-like at short range
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  // Plane through (0, 0, -0.1) with normal tilted 5 deg about x: z = -0.1 + y tan(5 deg).
  const float tilt = 5.0f * static_cast<float>(M_PI) / 180.0f;
  const V3 n_true(0.0f, -std::sin(tilt), std::cos(tilt));
  const float off_true = 0.1f * std::cos(tilt);  // n . (0, 0, -0.1) + off = 0
  IndicatorParams p;
  std::vector<V3> cloud;
  // One point per 0.25 m ground cell over x in [1, 6), y in [-2.5, 2.5): 20 x 20 = 400 cells,
  // each point jittered within +-0.08 m of the cell centre (stays inside the cell).
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      for (int k = 0; k < 4; ++k) {
        const float x = 1.0f + 0.25f * (i + 0.5f) + 0.16f * (u01(rng) - 0.5f);
        const float y = -2.5f + 0.25f * (j + 0.5f) + 0.16f * (u01(rng) - 0.5f);
        cloud.emplace_back(x, y, -0.1f + y * std::tan(tilt) + noise(rng));
      }
    }
  }
  // 800 outliers: canopy and bushes 0.4-3 m above the plane.
  for (int k = 0; k < 800; ++k) {
    const float x = 1.0f + 5.0f * u01(rng), y = -2.5f + 5.0f * u01(rng);
    cloud.emplace_back(x, y, -0.1f + y * std::tan(tilt) + 0.4f + 2.6f * u01(rng));
  }
  const Plane pl = fitGroundPlane(cloud, p);
  ASSERT_TRUE(pl.fitted);
  // Least squares on 1600 inliers with 1 cm noise over a 5 m patch: the normal's error is of
  // order 0.01 / (5 sqrt(1600)) rad; 0.005 rad (0.3 deg) is a generous bound.
  EXPECT_LT(std::acos(std::min(1.0f, pl.normal.dot(n_true))), 0.005f);
  EXPECT_NEAR(pl.offset, off_true, 0.01f);  // 1 cm = the noise sigma
  EXPECT_GE(pl.inliers, 1550u);             // 1600 inliers, 5 cm = 5 sigma band
  EXPECT_LE(pl.inliers, 1600u);
  // Every ground cell holds points within D_max = 15 cm (15 sigma); outliers are >= 40 cm up.
  EXPECT_EQ(groundPlaneCells(cloud, pl, p), 400u);
}

TEST(GroundPlane, ALargerVerticalWallIsNotTakenForTheGround) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::vector<V3> cloud;
  for (int k = 0; k < 600; ++k) cloud.emplace_back(1 + 4 * u01(rng), -1 + 2 * u01(rng), 0.0f);
  // A canopy wall twice as large at y = 2.
  for (int k = 0; k < 1200; ++k) cloud.emplace_back(1 + 4 * u01(rng), 2.0f, 0.3f + 3 * u01(rng));
  const Plane pl = fitGroundPlane(cloud, IndicatorParams());
  ASSERT_TRUE(pl.fitted);
  EXPECT_GT(pl.normal.z(), 0.999f);
  EXPECT_NEAR(pl.offset, 0.0f, 1e-3f);
  EXPECT_EQ(pl.inliers, 600u);
}

TEST(GroundPlane, EmptyCloudFallsBackToTheFlatGround) {
  IndicatorParams p;
  p.fallback_ground_height = -0.05;
  const Plane pl = fitGroundPlane({}, p);
  EXPECT_FALSE(pl.fitted);
  EXPECT_FLOAT_EQ(pl.height(V3(3.0f, 1.0f, 0.0f)), 0.05f);
  const IndicatorFrame f = computeIndicators(lmsScan(), {}, Pose2(), p);
  EXPECT_EQ(f.y_gp, 0.0);
  EXPECT_EQ(f.y_o, 0.0);
  EXPECT_EQ(f.y_ls, 0.0);
  EXPECT_FALSE(f.line.valid);
}

// ----------------------------------------------------------------------- y_o

TEST(Obstacles, ABoxCountsItsExactCellsAndTheGroundDoesNot) {
  IndicatorParams p;  // 0.2 m cells, D_max 0.15
  std::vector<V3> cloud;
  // Ground 5 cm above z = 0 over x 1..7, y -3..3 (below D_max: ground).
  for (float x = 1.05f; x < 7.0f; x += 0.1f) {
    for (float y = -2.95f; y < 3.0f; y += 0.1f) cloud.emplace_back(x, y, 0.02f);
  }
  // A box x in [2.0, 2.6), y in [-0.4, 0.4), z in [0.4, 1.0): 3 x 4 x 3 = 36 cells; sampled at
  // 5 cm inside the cells (never on a cell boundary).
  for (float x = 2.025f; x < 2.6f; x += 0.05f) {
    for (float y = -0.375f; y < 0.4f; y += 0.05f) {
      for (float z = 0.425f; z < 1.0f; z += 0.05f) cloud.emplace_back(x, y, z);
    }
  }
  const IndicatorFrame f = computeIndicators(lmsScan(), cloud, Pose2(), p);
  ASSERT_TRUE(f.ground.fitted);
  EXPECT_EQ(f.y_o, 36.0);
  const auto cols = obstacleColumns(cloud, f.ground, p);
  ASSERT_EQ(cols.size(), 12u);
  for (const auto& c : cols) EXPECT_EQ(c.count, 3);
  // The ground grid: x 1..7, y -3..3 in 0.25 m cells = 24 x 24.
  EXPECT_EQ(f.y_gp, 576.0);
}

TEST(Obstacles, LaserReturnsAreObstaclesAtTheMountHeight) {
  IndicatorParams p;
  PlanarScan s = lmsScan();
  s.ranges[180] = 3.05f;  // straight ahead: x = 1.9 + 3.05 = 4.95, z = 0.55
  const IndicatorFrame f = computeIndicators(s, {}, Pose2(), p);
  EXPECT_EQ(f.y_o, 1.0);
  p.laser_mount.z = 0.1;  // below D_max: the return would be ground
  EXPECT_EQ(computeIndicators(s, {}, Pose2(), p).y_o, 0.0);
}

// ----------------------------------------------------------------------- y_ls

TEST(LineStructure, APointLineGivesTheKnownLine) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  IndicatorParams p;
  std::vector<V3> pts;
  // A fence y = 0.5 x - 1 from x = 0 to 8, 0.3 .. 1.1 m high (4 cells), points every 2 cm.
  for (float x = 0.0f; x < 8.0f; x += 0.02f) {
    for (float z = 0.31f; z < 1.1f; z += 0.2f) pts.emplace_back(x, 0.5f * x - 1.0f, z);
  }
  // 150 clutter points (bushes).
  for (int k = 0; k < 150; ++k) pts.emplace_back(8 * u01(rng), 6 * u01(rng) - 3, 0.3f + u01(rng));
  const Plane flat;
  const auto cols = obstacleColumns(pts, flat, p);
  double score = 0.0;
  const auto line = fitLineStructure(cols, p, score);
  ASSERT_TRUE(line.valid);
  // Direction within 1 deg: the fit spans 9 m, cell quantisation 0.2 m gives ~0.2/9 rad scatter
  // of single cells, least squares over ~45 columns reduces it well below 1 deg.
  const Eigen::Vector2f d_true = Eigen::Vector2f(1.0f, 0.5f).normalized();
  EXPECT_GT(std::abs(line.direction.dot(d_true)), std::cos(1.0f * M_PI / 180.0f));
  // Distance of the origin to the line: |-1| / sqrt(1.25) = 0.894 m; within half a cell.
  EXPECT_NEAR(line.point.norm(), 1.0f / std::sqrt(1.25f), 0.1f);
  // The fence alone: columns within 0.75 cells of the line, 4 cells high each.
  std::vector<V3> fence(pts.begin(), pts.end() - 150);
  const auto fcols = obstacleColumns(fence, flat, p);
  double fence_total = 0.0;
  for (const auto& c : fcols) fence_total += c.count;
  EXPECT_GE(score, 0.9 * fence_total);  // the whole fence is on the line (clutter may add)
  EXPECT_LE(score, fence_total + 150.0 * 1.0);
}

TEST(LineStructure, ScoreSumsColumnHeightsNotColumns) {
  IndicatorParams p;
  std::vector<ObstacleColumn> cols;
  auto add = [&](float x, float y, int count) {
    ObstacleColumn c;
    c.centre = Eigen::Vector2f(x, y);
    c.count = count;
    cols.push_back(c);
  };
  // 12 low columns (1 cell) along y = -2 and 8 tall ones (5 cells, a hedge) along y = +2.
  for (int i = 0; i < 12; ++i) add(0.1f + 0.2f * i, -2.1f, 1);
  for (int i = 0; i < 8; ++i) add(0.1f + 0.2f * i, 2.1f, 5);
  double score = 0.0;
  const auto line = fitLineStructure(cols, p, score);
  ASSERT_TRUE(line.valid);
  EXPECT_EQ(score, 40.0);  // 8 x 5 beats 12 x 1
  EXPECT_NEAR(line.point.y(), 2.1f, 1e-4f);
  double none = -1.0;
  EXPECT_FALSE(fitLineStructure({}, p, none).valid);
  EXPECT_EQ(none, 0.0);
}

// ----------------------------------------------------------------------- y_re

TEST(RowEnd, HedgeEndingAtAKnownDistanceIsFoundWithinOneSlice) {
  IndicatorParams p;
  // Tractor in the lane 2 m left of the row, at x = 10, driving +x: the end is 5 m ahead.
  const Pose2 pose{10.0, 2.0, 0.0};
  const PlanarScan s = castScan(pose, p, {}, 0.0, {{0.0, 0.0, 15.0}});
  const RowEnd re = detectRowEnd(s, rowInBase(pose, 0.0), p);
  ASSERT_TRUE(re.valid);
  // The last slice with detections contains x = 15: the detected end lies in (5, 5 + slice].
  EXPECT_GT(re.distance, 5.0 - 1e-9);
  EXPECT_LE(re.distance, 5.0 + p.slice_length + 1e-9);
  // The statistic is the GLR sum over the slices after the end, where rho = 0:
  // sum looks_i * (mu/2 - 0) / (1 - mu) (src/indicators.cpp).
  const long k = std::lround((re.distance - p.laser_mount.x) / p.slice_length) - 1;
  double expected = 0.0;
  for (std::size_t i = static_cast<std::size_t>(k + 1); i < re.looks.size(); ++i) {
    if (re.looks[i] == 0) continue;
    EXPECT_EQ(re.density[i], 0.0) << i;
    expected += re.looks[i] * 0.5 * re.mu_row / (1.0 - re.mu_row);
  }
  EXPECT_GT(expected, 1.0);
  EXPECT_NEAR(re.statistic, expected, 1e-9 * expected);
  // In-row density: every beam that reaches the hedge returns from it -> rho = 1 before the
  // end, 0 after, so mu_row = the observed fraction of the window that is hedge.
  EXPECT_GT(re.mu_row, 0.2);

  // The same hedge running on to x = 40: no end inside the window, which reaches
  // 1.9 + sqrt(8^2 - 2^2) = 9.65 m ahead of base_link; the last observed slice ends there.
  const PlanarScan s2 = castScan(pose, p, {}, 0.0, {{0.0, 0.0, 40.0}});
  const RowEnd through = detectRowEnd(s2, rowInBase(pose, 0.0), p);
  ASSERT_TRUE(through.valid);
  EXPECT_GT(through.distance, 9.65 - p.slice_length - 1e-9);
  EXPECT_LT(through.statistic, 1e-9);  // rho = 1 in every observed slice: g never drops
}

TEST(RowEnd, TrunkRowEndsAtTheLastTreeAndReverseDrivingLooksTheOtherWay) {
  IndicatorParams p;
  const auto trunks = trunksUpTo(15.0);  // last tree at x = 15
  const Pose2 pose{10.0, 2.0, 0.0};
  const RowEnd re = detectRowEnd(castScan(pose, p, trunks, 0.08, {}), rowInBase(pose, 0.0), p);
  ASSERT_TRUE(re.valid);
  // Returns lie on the last trunk's facing surface, x in [15 - r, 15 + r]: within one slice
  // plus the trunk radius of the last tree.
  EXPECT_NEAR(re.distance, 5.0, p.slice_length + 0.08);

  // Driving -x at x = 6: the row's start (x = 0) is the end ahead, 6 m from base_link.
  const Pose2 back{6.0, 2.0, M_PI};
  const RowEnd rb = detectRowEnd(castScan(back, p, trunks, 0.08, {}), rowInBase(back, 0.0), p);
  ASSERT_TRUE(rb.valid);
  EXPECT_NEAR(rb.distance, 6.0, p.slice_length + 0.08);

  // Past the end (x = 25, the headland): nothing ahead of the laser, the end is at the laser.
  const Pose2 past{25.0, 2.0, 0.0};
  const RowEnd rp = detectRowEnd(castScan(past, p, trunks, 0.08, {}), rowInBase(past, 0.0), p);
  ASSERT_TRUE(rp.valid);
  EXPECT_NEAR(rp.distance, p.laser_mount.x, 1e-9);
  EXPECT_GT(rp.statistic, 0.0);
  EXPECT_NEAR(rp.mu_row, p.row_mu_min, 1e-12);

  // Without a row line nothing is followed: the end is at the laser, the start beyond the
  // window. Bad input is an error naming the value, not a crash or a giant allocation.
  const RowEnd nr = detectRowEnd(castScan(pose, p, trunks, 0.08, {}), Line2{}, p);
  EXPECT_FALSE(nr.valid);
  EXPECT_DOUBLE_EQ(nr.distance, p.laser_mount.x);
  EXPECT_NEAR(nr.nearest, p.laser_mount.x + 50 * p.slice_length, 1e-9);
  PlanarScan huge = lmsScan();
  huge.range_max = 1e12;
  EXPECT_THROW(detectRowEnd(huge, rowInBase(pose, 0.0), p), std::invalid_argument);
}

TEST(RowEnd, NearestDetectionIsTheRowStartAheadOrTheLaserInsideTheRow) {
  IndicatorParams p;
  const auto trunks = trunksUpTo(15.0);  // first tree at x = 0
  // In the headland 5 m before the row start, driving in along the lane 2 m beside it: the
  // first returns lie on the first trunk's facing surface, x in [-r, r] = [-0.08, 0.08], and
  // y_re_near is the near edge of their slice: within one slice plus the trunk radius of 5 m.
  const Pose2 in{-5.0, 2.0, 0.0};
  const RowEnd ri = detectRowEnd(castScan(in, p, trunks, 0.08, {}), rowInBase(in, 0.0), p);
  ASSERT_TRUE(ri.valid);
  EXPECT_NEAR(ri.nearest, 5.0, p.slice_length + 0.08);
  // Inside the row at x = 10 (laser at 11.9): the next trunk is at x = 12, 0.1 m ahead of the
  // laser, so the nearest detection is 1.9 + 0.1 m ahead of base_link, again within one slice
  // plus the trunk radius.
  const Pose2 mid{10.0, 2.0, 0.0};
  const RowEnd rm = detectRowEnd(castScan(mid, p, trunks, 0.08, {}), rowInBase(mid, 0.0), p);
  EXPECT_NEAR(rm.nearest, p.laser_mount.x + 0.1, p.slice_length + 0.08);
  // Past the end: no detection, the window's far end: laser offset + 50 slices of 0.16 m.
  const Pose2 past{25.0, 2.0, 0.0};
  const RowEnd rp = detectRowEnd(castScan(past, p, trunks, 0.08, {}), rowInBase(past, 0.0), p);
  EXPECT_NEAR(rp.nearest, p.laser_mount.x + 50 * p.slice_length, 1e-9);
}

TEST(RowEnd, SpecLiteralReferenceStillFindsAnEndButNotAContinuingRow) {
  // glr_reference_fraction = 1 (SPEC's literal sum of (rho - mu_row)): with mu_row estimated
  // over a window that holds an end, the drift is positive before it and the end is found;
  // with a hedge through the window the sum has zero drift (documented weakness).
  IndicatorParams p;
  p.glr_reference_fraction = 1.0;
  const Pose2 pose{10.0, 2.0, 0.0};
  const RowEnd re =
      detectRowEnd(castScan(pose, p, {}, 0.0, {{0.0, 0.0, 15.0}}), rowInBase(pose, 0.0), p);
  EXPECT_GT(re.distance, 5.0 - 1e-9);
  EXPECT_LE(re.distance, 5.0 + p.slice_length + 1e-9);
}

TEST(RowLines, BothRowsOfALaneAtAnAngleAreFoundWithoutAMap) {
  // Two trunk rows at y = 0 and y = 4.5 (trees every 1.5 m, radius 0.08), the tractor in the
  // lane at y = 2.0, yawed 0.2 rad to the rows: in base_link both lines run at -0.2 rad, the
  // right one 2.0 m and the left one 2.5 m from base_link, less the trunk radius (the returns
  // lie on the trunks' facing surfaces) within the inlier threshold.
  IndicatorParams p;
  std::vector<Eigen::Vector2d> trunks;
  for (int k = -10; k <= 30; ++k) {
    trunks.emplace_back(1.5 * k, 0.0);
    trunks.emplace_back(1.5 * k, 4.5);
  }
  const Pose2 pose{10.0, 2.0, 0.2};
  const auto pts =
      orchard_semantic::laserPoints(castScan(pose, p, trunks, 0.08, {}), p.laser_mount);
  const RowLines r = detectRowLines(pts, p);
  ASSERT_TRUE(r.left.valid);
  ASSERT_TRUE(r.right.valid);
  ASSERT_TRUE(r.lane);
  EXPECT_NEAR(r.lane_angle, -0.2, 0.03);
  EXPECT_GT(r.left.direction.x(), 0.9f);  // oriented forward
  const Line2 left = rowInBase(pose, 4.5), right = rowInBase(pose, 0.0);
  // the detected lines are the true rows (shifted by the trunk radius): both ends of the part
  // the fan sees (2 to 8 m ahead) lie on them within the inlier threshold
  for (float x : {2.0f, 8.0f}) {
    auto on = [x](const Line2& l) {  // the point of l at base_link x
      const float t = (x - l.point.x()) / l.direction.x();
      return Eigen::Vector2f(l.point + t * l.direction);
    };
    EXPECT_LT(left.distance(on(r.left)), p.row_line_threshold + 0.08) << x;
    EXPECT_LT(right.distance(on(r.right)), p.row_line_threshold + 0.08) << x;
  }
  // The row end along the detected line equals the one along the true line within a slice.
  const PlanarScan s = castScan(pose, p, trunks, 0.08, {});
  const RowEnd along_true = detectRowEnd(s, right, p);
  const RowEnd along_seen = detectRowEnd(s, *r.best(), p);
  EXPECT_NEAR(along_seen.distance, along_true.distance, p.slice_length + 1e-9);
}

TEST(RowLines, APersonOrTheRowEndsOfAHeadlandAreNoRowLine) {
  IndicatorParams p;
  // A person (a 0.25 m circle) 1.5 m beside the tractor and 4 m ahead: too short a line.
  const Pose2 pose{0.0, 0.0, 0.0};
  const auto person =
      orchard_semantic::laserPoints(castScan(pose, p, {{4.0, 1.5}}, 0.25, {}), p.laser_mount);
  ASSERT_GT(person.size(), p.row_line_min_inliers);
  const RowLines a = detectRowLines(person, p);
  EXPECT_FALSE(a.left.valid);
  EXPECT_FALSE(a.right.valid);
  EXPECT_EQ(a.best(), nullptr);
  // Driving along a headland past row ends every 4.5 m (rows along y, their last trees at
  // x = 3 + 4.5 k, y = 2.5 .. 20 on the left): the row lines run across the tractor's axis,
  // the row ends line up beside it at y = 2.5 (one side only): no lane.
  std::vector<Eigen::Vector2d> ends;
  for (int k = 0; k < 6; ++k)
    for (int j = 0; j < 12; ++j) ends.emplace_back(3.0 + 4.5 * k, 2.5 + 1.5 * j);
  const auto hp = orchard_semantic::laserPoints(castScan(pose, p, ends, 0.08, {}), p.laser_mount);
  const RowLines h = detectRowLines(hp, p);
  EXPECT_FALSE(h.lane);
  EXPECT_FALSE(h.right.valid);
  if (h.left.valid) EXPECT_LT(std::abs(h.left.direction.y()), std::sin(p.row_line_max_angle));
}

TEST(RowLines, TheFrameDoesNotDependOnAnythingButTheSensors) {
  // The same scan and cloud at two different poses give the same indicators without a wall
  // memory (the pose only places the returns in the memory): nothing reads a map.
  IndicatorParams p;
  const auto trunks = trunksUpTo(15.0);
  const PlanarScan s = castScan({10.0, 2.0, 0.0}, p, trunks, 0.08, {});
  const IndicatorFrame a = computeIndicators(s, {}, Pose2{10.0, 2.0, 0.0}, p);
  const IndicatorFrame b = computeIndicators(s, {}, Pose2{-300.0, 55.0, 1.0}, p);
  EXPECT_EQ(a.values(), b.values());
}

// ----------------------------------------------------------------------- corridor

TEST(Corridor, GapAndSidesInALaneAndAtAHeadland) {
  IndicatorParams p;
  // Lane: hedges 1.5 m right and 2.5 m left over x 0..20.
  const Pose2 pose{0.0, 0.0, 0.0};
  const PlanarScan lane = castScan(pose, p, {}, 0.0, {{-1.5, -5.0, 20.0}, {2.5, -5.0, 20.0}});
  const IndicatorFrame f = computeIndicators(lane, {}, pose, p);
  // The nearest return left is the beam at 90 deg: 2.5 m (0.5 deg beams hit it within mm).
  EXPECT_NEAR(f.y_gap, 4.0, 1e-3);
  EXPECT_DOUBLE_EQ(f.y_sides, 1.0);  // every 2 m bin of the 6 m window sees both hedges
  // Headland: structure on the right only.
  const PlanarScan one = castScan(pose, p, {}, 0.0, {{-1.5, -5.0, 20.0}});
  const IndicatorFrame h = computeIndicators(one, {}, pose, p);
  EXPECT_NEAR(h.y_gap, 1.5 + p.side_lateral_max, 1e-3);
  EXPECT_DOUBLE_EQ(h.y_sides, 0.0);
}

TEST(SideExtent, WallsEndingAndStartingAtKnownDistancesAheadOfTheLaser) {
  IndicatorParams p;
  const Pose2 pose{0.0, 0.0, 0.0};  // laser at x = 1.9
  // Driving out: hedges 2.25 m left and right from x = -5 to x = 5. The beams at exactly
  // +-90 deg (361 beams, 0.5 deg) hit beside the laser: start = 0 within one beam spacing there
  // (2.25 m * 0.5 deg = 0.0196 m; rounding can put the 90 deg return a hair behind). The last
  // return is on the beam nearest the hedge end, 5 - 1.9 = 3.1 m ahead; beams there are 2.25 /
  // sin^2(36 deg)
  // * 0.5 deg = 0.057 m apart along the hedge: tolerance 0.06 m.
  const PlanarScan out = castScan(pose, p, {}, 0.0, {{2.25, -5.0, 5.0}, {-2.25, -5.0, 5.0}});
  double start = -1.0, end = -1.0;
  sideExtent(laserPoints(out, p.laser_mount), p, start, end);
  EXPECT_NEAR(start, 0.0, 0.02);
  EXPECT_NEAR(end, 3.1, 0.06);
  EXPECT_LE(end, 3.1 + 1e-6);
  // Driving in: the left wall starts 4 m ahead of base_link (2.1 m ahead of the laser, beams
  // 2.25 / sin^2(47 deg) * 0.5 deg = 0.037 m apart), the right one beside the laser; both run
  // past the 6 m window, whose last returns lie within one beam spacing (0.16 m at 20.6 deg) of
  // its end. A person in the own path (on the centre line 5.5 m ahead of the laser, inside
  // side_lateral_min, hiding only beams within 3 deg of straight ahead) is not a wall.
  const PlanarScan in = castScan(pose, p, {Eigen::Vector2d(7.4, 0.0)}, 0.25,
                                 {{2.25, 4.0, 30.0}, {-2.25, -5.0, 30.0}});
  sideExtent(laserPoints(in, p.laser_mount), p, start, end);
  EXPECT_NEAR(start, 2.1, 0.04);
  EXPECT_GE(start, 2.1 - 1e-6);
  EXPECT_NEAR(end, p.side_window, 0.17);
  EXPECT_LT(end, p.side_window);
  // One wall only (a headland along a fence): start = side_window, end = 0.
  const PlanarScan one = castScan(pose, p, {}, 0.0, {{-2.25, -5.0, 30.0}});
  const IndicatorFrame f = computeIndicators(one, {}, pose, p);
  EXPECT_DOUBLE_EQ(f.y_side_start, p.side_window);
  EXPECT_DOUBLE_EQ(f.y_side_end, 0.0);
  p.side_lateral_min = p.side_lateral_max;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

// ----------------------------------------------------------------------- a whole frame

namespace {

// An orchard-like frame: tractor in a lane 4.5 m wide, trunk rows at y = +-2.25 with trees
// every 1.5 m, plus a 4800-point stereo cloud (80 x 60 rays) of ground and canopy walls.
void orchardFrame(const IndicatorParams& p, PlanarScan& scan, std::vector<V3>& cloud,
                  const Pose2& pose) {
  std::vector<Eigen::Vector2d> trunks;
  for (int k = -10; k < 40; ++k) {
    trunks.emplace_back(1.5 * k, 2.25);
    trunks.emplace_back(1.5 * k, -2.25);
  }
  scan = castScan(pose, p, trunks, 0.09, {});
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.03f);
  cloud.clear();
  for (int i = 0; i < 80; ++i) {
    for (int j = 0; j < 60; ++j) {
      const float x = 2.0f + 0.1f * static_cast<float>(i);
      const float y = -2.9f + 0.1f * static_cast<float>(j);
      if (std::abs(y) < 1.6f)
        cloud.emplace_back(x, y, noise(rng));  // ground
      else
        cloud.emplace_back(x, y > 0 ? 1.7f : -1.7f, 0.6f + 0.05f * (j % 40));  // canopy
    }
  }
}

}  // namespace

TEST(Frame, OrchardFrameIsPlausibleAndFastEnough) {
  IndicatorParams p;
  const Pose2 pose{0.3, 0.2, 0.0};
  PlanarScan scan;
  std::vector<V3> cloud;
  orchardFrame(p, scan, cloud, pose);
  ASSERT_EQ(scan.ranges.size(), 361u);
  ASSERT_EQ(cloud.size(), 4800u);
  // Median CPU time (std::clock: immune to other processes on the shared machine) of 15 frames.
  std::vector<double> ms;
  IndicatorFrame f;
  for (int k = 0; k < 15; ++k) {
    const std::clock_t t0 = std::clock();
    f = computeIndicators(scan, cloud, pose, p);
    ms.push_back(1e3 * static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC);
  }
  std::sort(ms.begin(), ms.end());
  std::printf("[ timing ] indicators per frame (361 beams + 4800 points): median %.2f ms CPU\n",
              ms[ms.size() / 2]);
  RecordProperty("frame_ms", std::to_string(ms[ms.size() / 2]));
  EXPECT_LT(ms[ms.size() / 2], 25.0);  // the sensor-rate target of the brief
  EXPECT_TRUE(f.ground.fitted);
  EXPECT_GT(f.ground.normal.z(), 0.999f);
  EXPECT_GT(f.y_gp, 100.0);
  EXPECT_GT(f.y_o, 100.0);
  // The strongest line is a canopy wall (x direction, 1.7 m off the centre line).
  ASSERT_TRUE(f.line.valid);
  EXPECT_GT(std::abs(f.line.direction.x()), 0.99f);
  EXPECT_NEAR(std::abs(f.line.point.y()), 1.7f, 0.2f);
  // Inside a lane whose rows run on: both row lines are detected and the end is beyond the
  // window.
  EXPECT_TRUE(f.rows.lane);
  EXPECT_GT(f.y_re_dist, 8.0);
  EXPECT_GT(f.y_sides, 0.6);  // trunks every 1.5 m fill (nearly) every 2 m bin on both sides
  EXPECT_LT(f.y_gap, 4.5);
}

// ----------------------------------------------------------------------- real laser logs

namespace {

// CARMEN FLASER lines of a gzip'ed log (read through gzip -dc: no copy of the data).
std::vector<PlanarScan> readCarmen(const std::string& path, double range_max) {
  std::vector<PlanarScan> scans;
  const std::string cmd = "gzip -dc '" + path + "'";
  std::unique_ptr<FILE, int (*)(FILE*)> f(popen(cmd.c_str(), "r"), pclose);
  if (!f) return scans;
  std::string line;
  char buf[8192];
  while (std::fgets(buf, sizeof buf, f.get()) != nullptr) {
    line = buf;
    if (line.rfind("FLASER ", 0) != 0) continue;
    std::istringstream is(line);
    std::string tag;
    int n = 0;
    is >> tag >> n;
    if (n <= 1) continue;
    PlanarScan s;
    s.angle_min = -M_PI / 2.0;
    s.angle_increment = M_PI / n;  // n beams over 180 deg, first at -90 deg (CARMEN FLASER)
    s.range_max = range_max;
    for (int i = 0; i < n; ++i) {
      double r = 0.0;
      is >> r;
      s.ranges.push_back(r >= range_max ? std::numeric_limits<float>::infinity()
                                        : static_cast<float>(r));
    }
    if (is) scans.push_back(s);
  }
  return scans;
}

}  // namespace

TEST(RealLaserLogs, FreeSpaceEqualsTheFanPolygonAreaAndLinesAreBounded) {
  for (const char* name : {"intel-corrected.log.gz", "aces-corrected.log.gz"}) {
    // Our configuration: 8 m max range (longer readings are no return, clamped).
    const auto scans = readCarmen(std::string(ORCHARD_SHARED_DATA) + "/laser/" + name, 8.0);
    ASSERT_GT(scans.size(), 400u) << name;  // README: 910 and 440 FLASER scans
    IndicatorParams p;
    p.laser_mount = {0.0, 0.0, 0.55, 0.0};
    std::size_t long_lines = 0;
    std::vector<double> rot_err;
    for (const auto& s : scans) {
      // y_fs against an independent formula: the shoelace area of the polygon laser origin ->
      // beam ends (clamped at range_max); a fan with increments < pi is star-shaped from the
      // origin, so both are the same sum of triangles. Float ranges: 1e-6 relative.
      orchard_common::Polygon2 poly{orchard_common::Point2(0.0, 0.0)};
      for (std::size_t i = 0; i < s.ranges.size(); ++i) {
        const double r = std::min<double>(s.ranges[i], s.range_max);
        const double a = s.angle_min + static_cast<double>(i) * s.angle_increment;
        poly.emplace_back(r * std::cos(a), r * std::sin(a));
      }
      const double fs = laserFreeSpace(s);
      ASSERT_NEAR(fs, orchard_common::signedArea(poly), 1e-6 * fs + 1e-9) << name;
      // Bounded by the all-max-range fan (each triangle <= r_max^2 sin(inc) / 2).
      ASSERT_LE(fs, (s.ranges.size() - 1) * 0.5 * 64.0 * std::sin(s.angle_increment) + 1e-9);
      ASSERT_GT(fs, 0.0);
      // Laser only: every column has one cell, so the line score is a cell count <= y_o, and
      // a line of 0.3 m width (2 x 0.75 cells) through a 16 m disc covers < 16 / 0.2 * 2 cells.
      const IndicatorFrame f = computeIndicators(s, {}, Pose2(), p);
      ASSERT_LE(f.y_ls, f.y_o);
      ASSERT_LT(f.y_ls, 160.0);
      if (f.y_o >= 2.0) ASSERT_GE(f.y_ls, 2.0);
      if (f.y_ls >= 10.0) ++long_lines;  // >= 2 m of straight wall
      // Rotating the scan by 30 deg (mount yaw) rotates the line by 30 deg.
      if (f.y_ls >= 20.0) {
        IndicatorParams q = p;
        q.laser_mount.yaw = M_PI / 6.0;
        const IndicatorFrame g = computeIndicators(s, {}, Pose2(), q);
        const double a0 = std::atan2(f.line.direction.y(), f.line.direction.x());
        const double a1 = std::atan2(g.line.direction.y(), g.line.direction.x());
        double e = std::remainder(a1 - a0 - M_PI / 6.0, M_PI);
        rot_err.push_back(std::abs(e));
      }
    }
    // Buildings are made of walls: in most frames the laser sees >= 2 m of one within 8 m.
    EXPECT_GT(static_cast<double>(long_lines) / scans.size(), 0.8) << name;
    ASSERT_GT(rot_err.size(), 50u) << name;
    std::sort(rot_err.begin(), rot_err.end());
    // Median error: a >= 4 m line quantised in 0.2 m cells is good to ~0.2/4 rad = 3 deg.
    EXPECT_LT(rot_err[rot_err.size() / 2], 3.0 * M_PI / 180.0) << name;
    std::printf(
        "[ data   ] %s: %zu scans, %.0f%% with a >= 2 m line, median rotation error "
        "%.2f deg\n",
        name, scans.size(), 100.0 * long_lines / scans.size(),
        rot_err[rot_err.size() / 2] * 180.0 / M_PI);
  }
}

// ----------------------------------------------------------------------- wall memory

namespace {
// A lane: two rows at y = +-1.6 from x = 0 to x = 20 (trunks of 0.35 m radius every 1.25 m,
// a canopy-like wall), `missing` trunk indices absent on the left row.
std::vector<Eigen::Vector2d> laneTrunks(const std::vector<int>& missing = {}) {
  std::vector<Eigen::Vector2d> t;
  for (int k = 0; 1.25 * k <= 20.0 + 1e-9; ++k) {
    if (std::find(missing.begin(), missing.end(), k) == missing.end())
      t.emplace_back(1.25 * k, 1.6);
    t.emplace_back(1.25 * k, -1.6);
  }
  return t;
}

// Drives along +x from x0 to x1 (0.04 m per frame, 25 frames/s) and returns {start, end} of the
// wall corridor at the last frame.
struct Extent {
  double first, second, edge;
};
Extent driveLane(orchard_semantic::WallMemory& m, const IndicatorParams& p,
                 const std::vector<Eigen::Vector2d>& trunks, double x0, double x1, double& t) {
  Extent r{0.0, 0.0, 0.0};
  for (double x = x0; x <= x1 + 1e-9; x += 0.04, t += 0.04) {
    const Pose2 pose{x, 0.0, 0.0};
    const PlanarScan s = castScan(pose, p, trunks, 0.35, {});
    const auto e = m.update(t, pose, orchard_semantic::laserPoints(s, p.laser_mount));
    r = {e.start, e.end, e.edge};
  }
  return r;
}
}  // namespace

TEST(WallMemory, SeesTheWallsEndAndStartBehindTheLaser) {
  // The walls span x in [-0.35, 20.35] (trunk radius). The fan starts at the laser, 1.9 m ahead
  // of base_link: only the memory sees a wall end or start between base_link and the laser or
  // behind base_link. Expected positions within one bin (0.25 m) plus the ray-cast sampling of a
  // round trunk's flank (a beam at 0.5 deg hits the trunk's near side first): 0.4 m.
  const IndicatorParams p;
  const auto trunks = laneTrunks();
  orchard_semantic::WallMemory m(p);
  double t = 0.0;
  auto r = driveLane(m, p, trunks, -12.0, -3.0, t);  // entering: walls start 2.65 m ahead
  EXPECT_NEAR(r.first, 2.65, 0.4);
  EXPECT_DOUBLE_EQ(r.second, p.wall_window);   // and go on beyond the window
  EXPECT_NEAR(r.edge, 2.65, 0.4);              // outside: + distance to the corridor
  r = driveLane(m, p, trunks, -2.96, 2.0, t);  // start now 2.35 m BEHIND base_link
  EXPECT_NEAR(r.first, -2.35, 0.4);
  EXPECT_NEAR(r.edge, -2.35, 0.4);             // inside: - distance to the nearer edge
  r = driveLane(m, p, trunks, 2.04, 10.0, t);  // mid-lane: walls over the whole window
  EXPECT_DOUBLE_EQ(r.first, -p.wall_window);
  EXPECT_DOUBLE_EQ(r.second, p.wall_window);
  EXPECT_DOUBLE_EQ(r.edge, -p.wall_window);
  r = driveLane(m, p, trunks, 10.04, 18.0, t);  // leaving: the end 2.35 m ahead
  EXPECT_NEAR(r.second, 2.35, 0.4);
  EXPECT_NEAR(r.edge, -2.35, 0.4);
  r = driveLane(m, p, trunks, 18.04, 21.5, t);  // the laser is past the end: memory only
  EXPECT_NEAR(r.second, -1.15, 0.4);
  EXPECT_DOUBLE_EQ(r.first, -p.wall_window);
  EXPECT_NEAR(r.edge, 1.15, 0.4);
  // Without memory the frame alone cannot tell: no side returns ahead of the laser any more.
  double start = 0.0, end = 0.0;
  orchard_semantic::sideExtent(
      orchard_semantic::laserPoints(castScan({21.5, 0.0, 0.0}, p, trunks, 0.35, {}), p.laser_mount),
      p, start, end);
  EXPECT_DOUBLE_EQ(end, 0.0);
  r = driveLane(m, p, trunks, 21.54, 40.0, t);  // far out: no walls in the window
  EXPECT_DOUBLE_EQ(r.first, p.wall_window);
  EXPECT_DOUBLE_EQ(r.second, -p.wall_window);
  EXPECT_DOUBLE_EQ(r.edge, p.wall_window);
}

TEST(WallMemory, TheProfileFollowsTheGivenAxisNotTheYaw) {
  // Leaving the lane as before, then turning on the spot by 60 deg at x = 21.5: along the
  // tractor's yaw the walls slide sideways out of the corridor band; along the row axis (yaw 0,
  // as computeIndicators takes it from the map) the end stays 1.15 m behind base_link.
  const IndicatorParams p;
  const auto trunks = laneTrunks();
  orchard_semantic::WallMemory along_row(p), along_yaw(p);
  double t = 0.0, t2 = 0.0;
  driveLane(along_row, p, trunks, -12.0, 21.5, t);
  driveLane(along_yaw, p, trunks, -12.0, 21.5, t2);
  const Pose2 turned{21.5, 0.0, M_PI / 3.0};
  const auto pts =
      orchard_semantic::laserPoints(castScan(turned, p, trunks, 0.35, {}), p.laser_mount);
  const auto a = along_row.update(t, turned, pts, 0.0);
  const auto b = along_yaw.update(t2, turned, pts);
  EXPECT_NEAR(a.end, -1.15, 0.4);
  EXPECT_NEAR(a.edge, 1.15, 0.4);
  EXPECT_DOUBLE_EQ(b.edge, p.wall_window);  // no corridor along the turned axis
}

TEST(WallMemory, TheLastLaneAxisIsHeldThroughATurnAndTurnsWithTheHeading) {
  // As above, but the lane axis is given while in the lane only (computeIndicators passes it
  // when the laser sees a lane) and NaN during the turn: the axis is held, the end stays 1.15 m
  // behind base_link.
  const IndicatorParams p;
  const auto trunks = laneTrunks();
  orchard_semantic::WallMemory m(p);
  double t = 0.0;
  for (double x = -12.0; x <= 21.5 + 1e-9; x += 0.04, t += 0.04) {
    const Pose2 pose{x, 0.0, 0.0};
    const auto pts =
        orchard_semantic::laserPoints(castScan(pose, p, trunks, 0.35, {}), p.laser_mount);
    m.update(t, pose, pts, x < 15.0 ? 0.0 : std::numeric_limits<double>::quiet_NaN());
  }
  const Pose2 turned{21.5, 0.0, M_PI / 3.0};
  const auto pts =
      orchard_semantic::laserPoints(castScan(turned, p, trunks, 0.35, {}), p.laser_mount);
  const auto a = m.update(t, turned, pts);
  EXPECT_NEAR(a.end, -1.15, 0.4);
  // y_lane_travel: the lane was last given at x = 14.96, 6.54 m ago (the turn is on the spot)
  EXPECT_NEAR(a.lane_travel, 21.5 - 14.96, 0.05);
  orchard_semantic::WallMemory fresh(p);
  EXPECT_DOUBLE_EQ(fresh.update(0.0, turned, pts).lane_travel, p.lane_travel_max);  // never seen
  // Reversed heading: the held axis is flipped to point forward (the walls are now ahead).
  const auto b = m.update(t + 0.04, Pose2{21.5, 0.0, M_PI}, pts);
  EXPECT_NEAR(b.start, 1.15, 0.4);
}

TEST(WallMemory, ClosesMissingTreesAndForgetsWithTravel) {
  IndicatorParams p;
  // three missing trunks on the left (a 5 m hole in the wall) stay inside the corridor
  const auto trunks = laneTrunks({7, 8, 9});
  orchard_semantic::WallMemory m(p);
  double t = 0.0;
  auto r = driveLane(m, p, trunks, -12.0, 11.0, t);
  EXPECT_DOUBLE_EQ(r.first, -p.wall_window);
  EXPECT_DOUBLE_EQ(r.second, p.wall_window);
  // a hole longer than wall_gap_fill is not closed: the corridor ends at it
  p.wall_gap_fill = 3.0;
  orchard_semantic::WallMemory short_fill(p);
  t = 0.0;
  r = driveLane(short_fill, p, trunks, -12.0, 7.0, t);  // hole x in [8.1, 12.1]: 1.1 m ahead
  EXPECT_NEAR(r.second, 1.1, 0.4);
  // memory is bounded by travel: after 25 m of driving beyond the lane nothing of it is left
  orchard_semantic::WallMemory b(IndicatorParams{});
  t = 0.0;
  driveLane(b, IndicatorParams{}, trunks, -12.0, 15.0, t);
  const std::size_t full = b.cells();
  EXPECT_GT(full, 100u);
  driveLane(b, IndicatorParams{}, {}, 15.04, 60.0, t);
  EXPECT_EQ(b.cells(), 0u);
}

TEST(WallMemory, ResetsOnTimeJumpsAndRelocalisation) {
  const IndicatorParams p;
  const auto trunks = laneTrunks();
  orchard_semantic::WallMemory m(p);
  double t = 100.0;
  driveLane(m, p, trunks, -12.0, 10.0, t);
  ASSERT_GT(m.cells(), 0u);
  // a time jump back of more than 1 s (bag loop, clock reset) forgets everything
  const auto none = std::vector<Eigen::Vector3f>{};
  auto r = m.update(t - 50.0, {10.0, 0.0, 0.0}, none);
  EXPECT_EQ(m.cells(), 0u);
  EXPECT_DOUBLE_EQ(r.start, p.wall_window);
  EXPECT_DOUBLE_EQ(r.end, -p.wall_window);
  // so does a pose jump (relocalisation) of more than WallMemory::jump_reset
  driveLane(m, p, trunks, 10.0, 12.0, t);
  ASSERT_GT(m.cells(), 0u);
  m.update(t + 0.04, {12.0 + 1.5 * orchard_semantic::WallMemory::jump_reset, 0.0, 0.0}, none);
  EXPECT_EQ(m.cells(), 0u);
  // NaN pose: reset, no crash
  m.update(t + 0.08, {std::nan(""), 0.0, 0.0}, none);
  EXPECT_EQ(m.cells(), 0u);
}

TEST(WallMemory, ParameterErrorsNameTheField) {
  IndicatorParams p;
  p.wall_cell = 0.5;  // larger than wall_bin
  try {
    orchard_semantic::WallMemory m(p);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("wall_cell"), std::string::npos) << e.what();
  }
}
