// SICK LMS-200 model: fan layout, ranges against analytic geometry within the range noise,
// mm codes, no-return code, blackout fault, determinism.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <iostream>
#include <string>

#include "orchard_sim/sensors.hpp"

using orchard_map::OrchardMap;
using orchard_sim::FaultSpec;
using orchard_sim::kLms200NoReturnMm;
using orchard_sim::LaserParams;
using orchard_sim::LaserScanData;
using orchard_sim::Point2;
using orchard_sim::Rng;
using orchard_sim::Scenario;
using orchard_sim::simulateLaser;
using orchard_sim::TractorState;
using orchard_sim::World;
using orchard_sim::WorldParams;

namespace {

const std::string kHeader =
    "name: test\n"
    "datum: {utm_zone: 32, hemisphere: N, easting: 700000.0, northing: 6170000.0}\n";
const std::string kFarRow =
    "rows:\n"
    "  - {id: far, start: [500.0, 500.0], end: [500.0, 501.0], tree_spacing: 2.0,"
    " trunk_radius: 0.1, canopy_radius: 0.5, canopy_height: [0.5, 2.0]}\n";

// A single tree at p (trunk radius 0.1 m, canopy 2..3 m: above the laser plane).
std::string tree(const std::string& id, Point2 p) {
  return "  - {id: " + id + ", start: [" + std::to_string(p.x()) + ", " + std::to_string(p.y()) +
         "], end: [" + std::to_string(p.x()) + ", " + std::to_string(p.y() + 0.5) +
         "], tree_spacing: 1.0, trunk_radius: 0.1, canopy_radius: 0.5,"
         " canopy_height: [2.0, 3.0]}\n";
}

OrchardMap load(const std::string& body) { return OrchardMap::loadString(kHeader + body, "test"); }

TractorState pose(double x, double y, double yaw, double t = 0.0) {
  TractorState s;
  s.t = t;
  s.x = x;
  s.y = y;
  s.yaw = yaw;
  return s;
}

// Tolerance of one reading: 5 sigma of the datasheet-like 15 mm noise plus the 0.5 mm
// quantisation of the mm codes.
double readingTolerance(const LaserParams& p) { return 5.0 * p.range_sigma + 0.0005; }

int beamAt(const LaserScanData& s, double angle) {
  return static_cast<int>(std::lround((angle - s.angle_min) / s.angle_increment));
}

}  // namespace

TEST(Laser, FanLayoutAndNoReturnCodes) {
  World world(load(kFarRow), Scenario{});
  Rng rng(1);
  LaserParams p;
  auto scan = simulateLaser(world, pose(0, 0, 0, 12.5), p, Scenario{}, rng);
  ASSERT_EQ(scan.ranges.size(), 361u);  // 180 deg at 0.5 deg, both ends included
  ASSERT_EQ(scan.raw_mm.size(), 361u);
  EXPECT_DOUBLE_EQ(scan.angle_min, -M_PI / 2);
  EXPECT_NEAR(scan.angle_min + 360 * scan.angle_increment, M_PI / 2, 1e-12);
  EXPECT_DOUBLE_EQ(scan.scan_time, 1.0 / 37.5);
  EXPECT_DOUBLE_EQ(scan.stamp, 12.5);
  // Open flat field, horizontal fan: no return anywhere: +Inf (REP-117) and the LMS-200
  // "measured value > maximum value" code, never NaN.
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    EXPECT_TRUE(std::isinf(scan.ranges[i]) && scan.ranges[i] > 0) << i;
    EXPECT_EQ(scan.raw_mm[i], kLms200NoReturnMm) << i;
  }
  EXPECT_EQ(kLms200NoReturnMm, 8183);
  p.resolution_deg = 1.0;
  p.rate = 75.0;
  scan = simulateLaser(world, pose(0, 0, 0), p, Scenario{}, rng);
  EXPECT_EQ(scan.ranges.size(), 181u);
  EXPECT_NEAR(scan.angle_increment, M_PI / 180, 1e-15);
  EXPECT_DOUBLE_EQ(scan.scan_time, 1.0 / 75.0);
}

TEST(Laser, TrunksOnBeamsAtSeveralAnglesFromAYawedTractor) {
  // Trees 4 m from the laser on the beams at -60, -30, 0, 30, 60 deg, tractor yawed 0.3 rad
  // at (2, 1): expected range 4 - 0.1 on those beams.
  LaserParams p;
  const double yaw = 0.3;
  const Point2 base(2.0, 1.0);
  const Eigen::Rotation2Dd rot(yaw);
  const Point2 laser = base + rot * p.mount.xyz.head<2>();
  const std::vector<double> angles{-60, -30, 0, 30, 60};
  std::string rows = "rows:\n";
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const double a = yaw + angles[i] * M_PI / 180;
    rows += tree("t" + std::to_string(i), laser + 4.0 * Point2(std::cos(a), std::sin(a)));
  }
  World world(load(rows), Scenario{});
  Rng rng(2);
  std::vector<double> sum(angles.size(), 0.0);
  const int scans = 200;
  for (int k = 0; k < scans; ++k) {
    const auto scan =
        simulateLaser(world, pose(base.x(), base.y(), yaw, 0.1 * k), p, Scenario{}, rng);
    for (std::size_t i = 0; i < angles.size(); ++i) {
      const int b = beamAt(scan, angles[i] * M_PI / 180);
      ASSERT_NEAR(scan.ranges[b], 3.9, readingTolerance(p)) << angles[i];
      ASSERT_EQ(scan.ranges[b], static_cast<float>(scan.raw_mm[b] * 1e-3));
      sum[i] += scan.ranges[b];
    }
    // Half a degree beside the 0 deg tree (0.035 m off its axis at 4 m, radius 0.1) still hits;
    // 3 deg beside it (0.21 m) misses.
    ASSERT_LT(scan.ranges[beamAt(scan, 0.5 * M_PI / 180)], 4.0);
    ASSERT_TRUE(std::isinf(scan.ranges[beamAt(scan, 3.0 * M_PI / 180)]));
  }
  // Mean over the scans: 4 standard errors of the noise plus the quantisation half-step.
  for (std::size_t i = 0; i < angles.size(); ++i) {
    EXPECT_NEAR(sum[i] / scans, 3.9, 4.0 * p.range_sigma / std::sqrt(scans) + 0.0005) << angles[i];
  }
}

TEST(Laser, BeamsRunCounterClockwiseFromTheRight) {
  // A tree 3 m to the left of the laser: seen by the last beam (+90 deg), not by the first.
  LaserParams p;
  World world(load("rows:\n" + tree("l", {p.mount.xyz.x(), 3.0})), Scenario{});
  Rng rng(3);
  const auto scan = simulateLaser(world, pose(0, 0, 0), p, Scenario{}, rng);
  EXPECT_NEAR(scan.ranges.back(), 2.9, readingTolerance(p));
  EXPECT_TRUE(std::isinf(scan.ranges.front()));
}

TEST(Laser, FenceAtAKnownDistance) {
  // A fence 4 m ahead of the laser, perpendicular to the heading; beams within +-50 deg reach
  // it within range (4 / cos 50 = 6.2 m), each stopped with the fence hit probability.
  LaserParams p;
  const double fx = p.mount.xyz.x() + 4.0;
  World world(load(kFarRow + "structures:\n  - {type: fence, points: [[" + std::to_string(fx) +
                   ", -30.0], [" + std::to_string(fx) + ", 30.0]], height: 1.2}\n"),
              Scenario{});
  Rng rng(4);
  int hits = 0, beams = 0;
  for (int k = 0; k < 40; ++k) {
    const auto scan = simulateLaser(world, pose(0, 0, 0), p, Scenario{}, rng);
    for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
      const double a = scan.angle_min + i * scan.angle_increment;
      if (std::abs(a) > 50.0 * M_PI / 180) continue;
      ++beams;
      if (std::isinf(scan.ranges[i])) continue;
      ++hits;
      ASSERT_NEAR(scan.ranges[i], 4.0 / std::cos(a), readingTolerance(p)) << a;
    }
  }
  const double pf = WorldParams{}.fence_hit_probability;
  EXPECT_NEAR(static_cast<double>(hits) / beams, pf, 4.0 * std::sqrt(pf * (1 - pf) / beams));
}

TEST(Laser, MountHeightIsAboveTheGroundAtTheTractorOnASlope) {
  // Ground rising 0.1 m/m toward +x; tractor at x = 10 (ground 1.0 m): the laser at 0.55 m
  // above it, at x = 11.9, sees the ground ahead where 0.1 x = 1.55, i.e. 3.6 m away.
  WorldParams wp;
  wp.ground_slope_x = 0.1;
  World world(load(kFarRow), Scenario{}, wp);
  LaserParams p;
  Rng rng(5);
  double sum = 0.0;
  const int scans = 100;
  for (int k = 0; k < scans; ++k) {
    const auto scan = simulateLaser(world, pose(10, 0, 0), p, Scenario{}, rng);
    const float r = scan.ranges[beamAt(scan, 0.0)];
    ASSERT_NEAR(r, 3.6, readingTolerance(p));
    sum += r;
    // Along the contour (+-90 deg) the ground stays 0.55 m below: no return.
    ASSERT_TRUE(std::isinf(scan.ranges.front()));
    ASSERT_TRUE(std::isinf(scan.ranges.back()));
  }
  EXPECT_NEAR(sum / scans, 3.6, 4.0 * p.range_sigma / std::sqrt(scans) + 0.0005);
}

TEST(Laser, BlackoutGivesNoReturnsAndDropoutStillScans) {
  LaserParams p;
  World world(load("rows:\n" + tree("a", {p.mount.xyz.x() + 3.0, 0.0})), Scenario{});
  Scenario s;
  s.faults.push_back(FaultSpec{"laser", "blackout", 5.0, 3.0, {}});
  s.faults.push_back(FaultSpec{"laser", "dropout", 20.0, 3.0, {}});
  Rng rng(6);
  auto scan = simulateLaser(world, pose(0, 0, 0, 6.0), p, s, rng);
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    ASSERT_TRUE(std::isinf(scan.ranges[i])) << i;
    ASSERT_EQ(scan.raw_mm[i], kLms200NoReturnMm) << i;
  }
  EXPECT_DOUBLE_EQ(scan.stamp, 6.0);
  for (double t : {4.9, 8.0, 21.0}) {  // before, at the end (exclusive) and during a dropout
    scan = simulateLaser(world, pose(0, 0, 0, t), p, s, rng);
    EXPECT_NEAR(scan.ranges[beamAt(scan, 0.0)], 2.9, readingTolerance(p)) << t;
  }
}

TEST(Laser, SameSeedSameScanAndCostOnTheDefaultMap) {
  const auto map =
      OrchardMap::loadFile(std::string(ORCHARD_REPO_DIR) + "/maps/default_orchard.yaml");
  World world(map, Scenario{});
  LaserParams p;
  // In the lane between d01 and d02, heading north.
  const TractorState truth = pose(2.25, 20.0, M_PI / 2);
  Rng a(7), b(7), c(8);
  const auto sa = simulateLaser(world, truth, p, Scenario{}, a);
  const auto sb = simulateLaser(world, truth, p, Scenario{}, b);
  const auto sc = simulateLaser(world, truth, p, Scenario{}, c);
  EXPECT_EQ(sa.raw_mm, sb.raw_mm);
  EXPECT_NE(sa.raw_mm, sc.raw_mm);
  // Between two dense rows the scanner sees foliage and trunks on most beams.
  int returns = 0;
  for (auto r : sa.ranges) returns += std::isfinite(r) ? 1 : 0;
  EXPECT_GT(returns, static_cast<int>(sa.ranges.size()) / 2);

  // For information only (not a test): cost per scan.
  const int n = 200;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) simulateLaser(world, truth, p, Scenario{}, a);
  const double us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() / n;
  std::cout << "[ info ] laser scan (361 beams, dense block): " << us << " us per scan, " << returns
            << " returns" << std::endl;
}

TEST(Laser, RejectsAResolutionTheLms200DoesNotHave) {
  World world(load(kFarRow), Scenario{});
  LaserParams p;
  p.resolution_deg = 0.25;
  Rng rng(9);
  try {
    simulateLaser(world, pose(0, 0, 0), p, Scenario{}, rng);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("resolution_deg = 0.25"), std::string::npos) << e.what();
  }
}
