#include "orchard_semantic/obstacle_grid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

using orchard_semantic::CollisionResult;
using orchard_semantic::Footprint;
using orchard_semantic::ObstacleGrid;
using orchard_semantic::ObstacleGridParams;
using V3 = Eigen::Vector3d;

namespace {

// Cell centres of the default 0.2 m grid are at (k + 0.5) * 0.2.
double centre(int k) { return (k + 0.5) * 0.2; }

// Points filling the cells [ix0, ix1) x [iy0, iy1) x [iz0, iz1) at their centres.
std::vector<V3> boxCells(int ix0, int ix1, int iy0, int iy1, int iz0, int iz1) {
  std::vector<V3> pts;
  for (int i = ix0; i < ix1; ++i) {
    for (int j = iy0; j < iy1; ++j) {
      for (int k = iz0; k < iz1; ++k) pts.emplace_back(centre(i), centre(j), centre(k));
    }
  }
  return pts;
}

bool knownFree(const ObstacleGrid& g, const V3& p) {
  return g.cellState(p) == orchard_semantic::CellState::kFree;
}

const V3 kSensor(0.1, 0.1, 0.5);  // a cell centre near the origin (laser height band)

}  // namespace

TEST(ObstacleGridParams, DefaultsValidAndErrorsNameTheField) {
  ObstacleGridParams p;
  EXPECT_NO_THROW(p.validate());
  p.window_radius = 5.0;  // < max_range: fresh cells would be deleted
  try {
    p.validate();
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("window_radius = 5"), std::string::npos) << e.what();
  }
  p = ObstacleGridParams();
  p.prob_hit = 0.4;
  EXPECT_THROW(ObstacleGrid{p}, std::invalid_argument);
  ObstacleGrid g;
  EXPECT_THROW(g.insert({V3(1, 0, 1)}, V3(0, 0, std::nan(""))), std::invalid_argument);
  EXPECT_THROW(g.insert({V3(1, 0, 1)}, kSensor, Eigen::Vector4d(0, 0, 2, 0)),
               std::invalid_argument);
  EXPECT_THROW(g.insert({V3(1, 0, 1)}, V3(1e5, 0, 0)), std::invalid_argument);  // > 6.5 km
  // Non-finite points are skipped.
  g.insert({V3(std::nan(""), 0, 1), V3(centre(10), centre(0), centre(3))}, kSensor);
  EXPECT_EQ(g.occupiedCentres().size(), 1u);
}

TEST(ObstacleGrid, InsertedBoxIsOccupiedCellByCell) {
  ObstacleGrid g;
  // A box of 3 x 2 x 4 cells ahead: x 5.0..5.6, y 0..0.4, z 0.4..1.2.
  const auto box = boxCells(25, 28, 0, 2, 2, 6);
  g.insert(box, kSensor);
  const auto occ = g.occupiedCentres();
  EXPECT_EQ(occ.size(), 24u);  // exactly the box's cells
  for (const auto& c : occ) {
    EXPECT_GE(c.x(), 5.0);
    EXPECT_LE(c.x(), 5.6);
    EXPECT_GE(c.z(), 0.4);
    EXPECT_LE(c.z(), 1.2);
  }
  EXPECT_TRUE(g.isOccupied(5.05, 0.15, 0.0, 2.0));
  EXPECT_TRUE(g.isOccupied(5.55, 0.35, 1.0, 1.2));
  EXPECT_FALSE(g.isOccupied(5.05, 0.15, 1.25, 3.0));  // above the box
  EXPECT_FALSE(g.isOccupied(5.05, 0.45, 0.0, 2.0));   // next column
  EXPECT_FALSE(g.isOccupied(3.0, 0.1, 0.0, 2.0));     // in front: carved free
  EXPECT_TRUE(knownFree(g, V3(3.0, 0.1, 0.5)));
}

TEST(ObstacleGrid, GroundPointsCarveFreeSpaceButAreNotObstacles) {
  ObstacleGridParams p;  // ground band 0.15 m
  ObstacleGrid g(p);
  std::vector<V3> ground;
  for (int i = 5; i < 40; ++i) {
    for (int j = -10; j < 10; ++j) ground.emplace_back(centre(i), centre(j), 0.05);
  }
  g.insert(ground, V3(0.1, 0.1, 1.5));  // stereo camera 1.5 m up looking down
  EXPECT_TRUE(g.occupiedCentres().empty());
  // The rays' interior is known free (half way to a ground point 6 m ahead).
  EXPECT_TRUE(knownFree(g, V3(3.1, 0.1, 0.7)));
  // The same points on a ground plane 0.3 m lower are 0.35 m high: obstacles.
  ObstacleGrid g2(p);
  g2.insert(ground, V3(0.1, 0.1, 1.5), Eigen::Vector4d(0, 0, 1, 0.3));
  EXPECT_EQ(g2.occupiedCentres().size(), ground.size());
}

TEST(ObstacleGrid, RaysThroughAFormerObstacleCarveItFree) {
  ObstacleGrid g;
  const V3 person(centre(25), centre(0), centre(2));  // 5.1, 0.1, 0.5
  g.insert({person}, kSensor);
  EXPECT_TRUE(g.isOccupied(person.x(), person.y(), 0.0, 2.0));
  // The person walks away; the laser now sees the wall behind at 8 m through that cell.
  // OctoMap log-odds: hit +0.85, miss -0.41 -> three misses make it free (0.85 - 1.22 < 0).
  const V3 wall(centre(40), centre(0), centre(2));
  for (int k = 0; k < 3; ++k) g.insert({wall}, kSensor);
  EXPECT_FALSE(g.isOccupied(person.x(), person.y(), 0.0, 2.0));
  EXPECT_TRUE(knownFree(g, person));
  EXPECT_TRUE(g.isOccupied(wall.x(), wall.y(), 0.0, 2.0));
  // A no-return beam passed as a point at 20 m: free up to max_range (10 m), no hit.
  ObstacleGrid g2;
  g2.insert({V3(20.1, 0.1, 0.5)}, kSensor);
  EXPECT_TRUE(g2.occupiedCentres().empty());
  EXPECT_TRUE(knownFree(g2, V3(9.7, 0.1, 0.5)));
  EXPECT_EQ(g2.cellState(V3(11.1, 0.1, 0.5)), orchard_semantic::CellState::kUnknown);
}

TEST(ObstacleGrid, FootprintAndSegmentQueries) {
  ObstacleGrid g;
  const V3 obstacle(centre(25), centre(0), centre(2));  // 5.1, 0.1, 0.5
  g.insert({obstacle}, kSensor);
  Footprint fp;  // front 2.6, rear 0.6, half width 0.8, z 0.2..3
  // At the origin facing +x: the front edge at x = 2.6, the cell centre 2.5 m beyond it.
  CollisionResult r = g.queryFootprint(fp, 0.0, 0.0, 0.0, 5.0);
  EXPECT_FALSE(r.collision);
  EXPECT_NEAR(r.distance, 2.5, 1e-5);  // float keys: ~1e-6 m
  EXPECT_NEAR(r.nearest.x(), 5.1, 1e-5);
  // Search radius shorter than the distance: nothing found.
  EXPECT_TRUE(std::isinf(g.queryFootprint(fp, 0.0, 0.0, 0.0, 2.0).distance));
  // 3 m ahead the tractor overlaps the cell.
  r = g.queryFootprint(fp, 3.0, 0.0, 0.0, 5.0);
  EXPECT_TRUE(r.collision);
  EXPECT_EQ(r.distance, 0.0);
  // Facing +y at the origin: the rectangle spans x in [-0.8, 0.8]: 4.3 m from the cell.
  EXPECT_NEAR(g.queryFootprint(fp, 0.0, 0.0, M_PI / 2.0, 5.0).distance, 4.3, 1e-5);
  // An obstacle below the footprint's height band does not count.
  Footprint high = fp;
  high.z_min = 1.0;
  EXPECT_FALSE(g.queryFootprint(high, 3.0, 0.0, 0.0, 5.0).collision);
  // Segments: straight through the cell, and 2 m to the side of it.
  EXPECT_TRUE(g.querySegment({0.0, 0.0}, {10.0, 0.0}, 0.8, 0.2, 3.0, 1.0).collision);
  r = g.querySegment({0.0, 2.0}, {10.0, 2.0}, 0.8, 0.2, 3.0, 3.0);
  EXPECT_FALSE(r.collision);
  EXPECT_NEAR(r.distance, 2.0 - 0.8 - 0.1, 1e-5);
  EXPECT_THROW(g.queryFootprint(fp, 0.0, 0.0, 0.0, -1.0), std::invalid_argument);
}

namespace {

// A laser-like fan (91 beams, 2 deg) at 0.55 m from (x, y) against two trunk rows at
// y = +-2.25 (trees every 1.5 m, r = 0.1); misses are points at 12 m (beyond max_range).
std::vector<V3> orchardFan(double x, double y, double yaw) {
  std::vector<V3> pts;
  for (int i = 0; i <= 90; ++i) {
    const double a = yaw - M_PI / 2.0 + i * M_PI / 90.0;
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    double best = 12.0;
    for (const double ry : {-2.25, 2.25}) {
      const double k0 = std::floor((x - 12.0) / 1.5), k1 = std::ceil((x + 12.0) / 1.5);
      for (double k = k0; k <= k1; ++k) {
        const Eigen::Vector2d oc(x - 1.5 * k, y - ry);
        const double b = oc.dot(d), disc = b * b - (oc.squaredNorm() - 0.01);
        if (disc < 0.0) continue;
        const double t = -b - std::sqrt(disc);
        if (t > 0.0) best = std::min(best, t);
      }
    }
    pts.emplace_back(x + best * d.x(), y + best * d.y(), 0.55);
  }
  return pts;
}

}  // namespace

TEST(ObstacleGrid, RollingWindowBoundsMemoryOnALongDrive) {
  ObstacleGridParams p;
  p.window_radius = 20.0;
  p.window_update_distance = 2.0;
  // Bound: the fans touch one z layer of cells (a horizontal scan plane; single-layer cells
  // cannot be pruned into a parent), and after a clean-up every leaf lies within R of its
  // centre; new leaves lie within max_range + update distance = 12 m < R of it. So the leaves
  // are at most the cells of a disc of radius R + half a cell diagonal.
  const double bound = M_PI * std::pow(p.window_radius + 0.15, 2) / (0.2 * 0.2);
  ObstacleGrid g(p);
  std::size_t max_leaves = 0, leaves_at_100 = 0, mem_at_100 = 0, max_mem = 0;
  const double step = 4.0;
  for (double x = 0.0; x <= 1200.0; x += step) {  // 1.2 km along a lane (y = 0)
    g.setTractorPosition({x, 0.0});
    g.insert(orchardFan(x + 1.9, 0.0, 0.0), V3(x + 1.9, 0.0, 0.55));
    max_leaves = std::max(max_leaves, g.leafCount());
    max_mem = std::max(max_mem, g.memoryBytes());
    if (x == 100.0) {
      leaves_at_100 = g.leafCount();
      mem_at_100 = g.memoryBytes();
    }
  }
  std::printf(
      "[ window ] max leaves %zu (bound %.0f), at 100 m %zu; memory max %zu B, at 100 m "
      "%zu B\n",
      max_leaves, bound, leaves_at_100, max_mem, mem_at_100);
  EXPECT_LE(static_cast<double>(max_leaves), bound);
  // The orchard is periodic along x: once the window is full (100 m > 2 R) the map is in a
  // steady state; 1.1 km later it holds the same amount within a few cells' jitter.
  EXPECT_GT(leaves_at_100, 1000u);
  EXPECT_LE(max_mem, mem_at_100 * 13 / 10);
  // The occupied cells near the tractor survived the clean-ups (trunks ahead of it).
  EXPECT_FALSE(g.occupiedCentres().empty());
  for (const auto& c : g.occupiedCentres()) {
    EXPECT_LE(std::hypot(c.x() - 1200.0, c.y()), p.window_radius + 2.0 + 0.2);
  }

  // Control: without the window the same drive (shorter: 400 m) exceeds the bound, so the
  // bound above is a real constraint.
  ObstacleGrid unbounded(p);
  for (double x = 0.0; x <= 400.0; x += step) {
    unbounded.insert(orchardFan(x + 1.9, 0.0, 0.0), V3(x + 1.9, 0.0, 0.55));
  }
  EXPECT_GT(static_cast<double>(unbounded.leafCount()), bound);
}

TEST(ObstacleGrid, FrameInsertionTime) {
  // One laser scan (361 beams, 8 m) and one stereo frame (4800 points, 10 m max range) of an
  // orchard lane; printed for the report, bounded loosely (CPU time) as a regression guard.
  ObstacleGrid g;
  std::vector<V3> laser, stereo;
  for (int i = 0; i <= 360; ++i) {
    const double a = -M_PI / 2.0 + i * M_PI / 360.0;
    const double r = std::min(8.0, 2.25 / std::max(1e-3, std::abs(std::sin(a))));
    laser.emplace_back(1.9 + r * std::cos(a), r * std::sin(a), 0.55);
  }
  for (int i = 0; i < 80; ++i) {
    for (int j = 0; j < 60; ++j) {
      const double x = 2.0 + 0.1 * i, y = -2.9 + 0.1 * j;
      stereo.emplace_back(x, y, std::abs(y) < 1.6 ? 0.02 : 0.6 + 0.05 * (j % 40));
    }
  }
  const std::clock_t t0 = std::clock();
  const int frames = 5;
  for (int k = 0; k < frames; ++k) {
    g.insert(laser, V3(1.9, 0.0, 0.55));
    g.insert(stereo, V3(1.7, 0.0, 1.6));
  }
  const double ms = 1e3 * static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC / frames;
  std::printf("[ timing ] obstacle grid insertion (361 beams + 4800 points): %.1f ms CPU\n", ms);
  RecordProperty("insert_ms", std::to_string(ms));
  EXPECT_LT(ms, 250.0);
  EXPECT_FALSE(g.occupiedCentres().empty());
}
