// World ray casting against analytic geometry on small constructed maps.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>

#include "orchard_sim/world.hpp"

using orchard_map::OrchardMap;
using orchard_sim::ActorSpec;
using orchard_sim::HitKind;
using orchard_sim::Point2;
using orchard_sim::Rng;
using orchard_sim::Scenario;
using orchard_sim::Season;
using orchard_sim::World;
using orchard_sim::WorldParams;

namespace {

const std::string kHeader =
    "name: test\n"
    "datum: {utm_zone: 32, hemisphere: N, easting: 700000.0, northing: 6170000.0}\n";

// A far-away row so that a map has its mandatory rows but nothing near the test rays.
const std::string kFarRow =
    "rows:\n"
    "  - {id: far, start: [500.0, 500.0], end: [500.0, 501.0], tree_spacing: 2.0,"
    " trunk_radius: 0.1, canopy_radius: 0.5, canopy_height: [0.5, 2.0]}\n";

std::string row(const std::string& id, Point2 a, Point2 b, double spacing, double trunk,
                double canopy, double bottom, double top) {
  return "  - {id: " + id + ", start: [" + std::to_string(a.x()) + ", " + std::to_string(a.y()) +
         "], end: [" + std::to_string(b.x()) + ", " + std::to_string(b.y()) +
         "], tree_spacing: " + std::to_string(spacing) +
         ", trunk_radius: " + std::to_string(trunk) + ", canopy_radius: " + std::to_string(canopy) +
         ", canopy_height: [" + std::to_string(bottom) + ", " + std::to_string(top) + "]}\n";
}

OrchardMap load(const std::string& body) { return OrchardMap::loadString(kHeader + body, "test"); }

Scenario scenario(Season season = Season::kSummer) {
  Scenario s;
  s.season = season;
  return s;
}

Eigen::Vector3d horizontal(double angle) {
  return Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.0);
}

// Binomial 4-sigma half width for a hit fraction over n rays.
double binomial4(double p, int n) { return 4.0 * std::sqrt(p * (1.0 - p) / n); }

}  // namespace

TEST(World, SingleTrunkRangeIsDistanceMinusRadius) {
  // One tree at (5, 0), trunk radius 0.1, canopy well above the ray (2..3 m).
  const auto map = load("rows:\n" + row("a", {5, 0}, {5, 0.5}, 1.0, 0.1, 0.5, 2.0, 3.0));
  ASSERT_EQ(map.trees().size(), 1u);
  World world(map, scenario());
  Rng rng(1);
  // Through the centre: exact geometry, the world itself is noise-free.
  auto hit = world.castRay({0, 0, 0.5}, horizontal(0.0), 8.0, rng);
  EXPECT_EQ(hit.kind, HitKind::kTrunk);
  EXPECT_NEAR(hit.range, 4.9, 1e-9);
  // Off-centre by 0.06 m: the chord entry at 5 - sqrt(0.1^2 - 0.06^2).
  hit = world.castRay({0, 0.06, 0.5}, horizontal(0.0), 8.0, rng);
  EXPECT_EQ(hit.kind, HitKind::kTrunk);
  EXPECT_NEAR(hit.range, 5.0 - std::sqrt(0.01 - 0.0036), 1e-9);
  // Past the trunk by 0.11 m: nothing (no ground hit for a horizontal ray on flat ground).
  hit = world.castRay({0, 0.11, 0.5}, horizontal(0.0), 8.0, rng);
  EXPECT_EQ(hit.kind, HitKind::kNone);
  EXPECT_TRUE(std::isinf(hit.range));
  // Above the tree top (3 m): nothing; beyond max_range: nothing.
  EXPECT_EQ(world.castRay({0, 0, 3.2}, horizontal(0.0), 8.0, rng).kind, HitKind::kNone);
  EXPECT_EQ(world.castRay({0, 0, 0.5}, horizontal(0.0), 4.8, rng).kind, HitKind::kNone);
  // From the other side and from outside the grid.
  hit = world.castRay({12, 0, 0.5}, horizontal(M_PI), 8.0, rng);
  EXPECT_NEAR(hit.range, 6.9, 1e-9);
}

TEST(World, RowOfTrunksAndWallAtSeveralAngles) {
  // Trunks at x = 3, y = -6 .. 6 every 1.5 m (radius 0.1, canopies above 2.5 m), and a wall at
  // x = 6. From the origin at 0.5 m: rays aimed at trunk centres hit at distance - radius,
  // rays through the gaps reach the wall at 6 / cos(angle).
  const auto map = load("rows:\n" + row("a", {3, -6}, {3, 6}, 1.5, 0.1, 0.5, 2.5, 3.0) +
                        "structures:\n  - {type: wall, points: [[6.0, -20.0], [6.0, 20.0]],"
                        " height: 2.0}\n");
  World world(map, scenario());
  Rng rng(2);
  for (int k = -4; k <= 4; ++k) {
    const double y = 1.5 * k;
    const auto hit = world.castRay({0, 0, 0.5}, horizontal(std::atan2(y, 3.0)), 8.0, rng);
    EXPECT_EQ(hit.kind, HitKind::kTrunk) << k;
    EXPECT_NEAR(hit.range, std::hypot(3.0, y) - 0.1, 1e-9) << k;
  }
  for (int k = -3; k < 3; ++k) {
    // Aimed at the middle of a gap at the row: at least 0.5 m clear of both trunks there.
    const double a = std::atan2(1.5 * k + 0.75, 3.0);
    const auto hit = world.castRay({0, 0, 0.5}, horizontal(a), 12.0, rng);
    EXPECT_EQ(hit.kind, HitKind::kStructure) << k;
    EXPECT_NEAR(hit.range, 6.0 / std::cos(a), 1e-9) << k;
  }
  // Above the wall (2 m) and the trunks (3 m) a ray sees nothing.
  EXPECT_EQ(world.castRay({0, 0, 3.5}, horizontal(0.0), 8.0, rng).kind, HitKind::kNone);
}

TEST(World, GridTraversalMatchesBruteForceOnALargeOrchard) {
  // 30 rows x 60 m of thin trunks; canopies only at 2.9..3 m, so horizontal rays at 0.5 m see
  // trunks only and the nearest hit is the analytic minimum over every tree.
  std::string rows = "rows:\n";
  for (int i = 0; i < 30; ++i) {
    rows += row("r" + std::to_string(i), {4.5 * i, 0}, {4.5 * i, 60}, 1.25, 0.09, 0.09, 2.9, 3.0);
  }
  const auto map = load(rows);
  World world(map, scenario());
  Rng rng(3), pick(4);
  std::uniform_real_distribution<double> ux(-5.0, 135.0), uy(-5.0, 65.0), ua(-M_PI, M_PI);
  int hits = 0;
  for (int n = 0; n < 3000; ++n) {
    const Eigen::Vector3d o(ux(pick), uy(pick), 0.5);
    const double a = ua(pick);
    const Eigen::Vector3d d = horizontal(a);
    double expected = std::numeric_limits<double>::infinity();
    for (const auto& t : map.trees()) {
      const Eigen::Vector2d f = o.head<2>() - t.position;
      const double b = f.dot(d.head<2>()), c = f.squaredNorm() - t.trunk_radius * t.trunk_radius;
      const double disc = b * b - c;
      if (disc < 0.0) continue;
      const double t0 = -b - std::sqrt(disc);
      if (c <= 0.0)
        expected = 0.0;  // inside a trunk
      else if (t0 >= 0.0)
        expected = std::min(expected, t0);
    }
    if (expected > 20.0) expected = std::numeric_limits<double>::infinity();
    const auto hit = world.castRay(o, d, 20.0, rng);
    if (std::isinf(expected)) {
      EXPECT_EQ(hit.kind, HitKind::kNone) << n;
    } else {
      ++hits;
      EXPECT_EQ(hit.kind, HitKind::kTrunk) << n;
      EXPECT_NEAR(hit.range, expected, 1e-9) << n;
    }
  }
  EXPECT_GT(hits, 1000);  // the comparison covered many hits
}

TEST(World, CanopyPorosityFollowsBeerLambert) {
  // One canopy of radius R at (5, 0), 0.5..3 m, thin trunk. Horizontal rays at 1.5 m offset
  // by b cross a chord L = 2 sqrt(R^2 - b^2) and miss the trunk (0.05 m). R = 1: the chord
  // lies in one grid cell; R = 2.5: it spans two cells (x = 4.3 .. 5.7 across the cell edge
  // at 4.49), which checks that a canopy is drawn once per ray, not once per cell.
  WorldParams params;
  for (const auto& [R, b] : {std::pair{1.0, 0.9}, std::pair{2.5, 2.4}})
    for (Season season : {Season::kSummer, Season::kWinter}) {
      const auto map = load("rows:\n" + row("a", {5, 0}, {5, 0.5}, 1.0, 0.05, R, 0.5, 3.0));
      const double L = 2.0 * std::sqrt(R * R - b * b);
      const double entry = 5.0 - 0.5 * L;
      const double k = season == Season::kSummer ? params.canopy_extinction_summer
                                                 : params.canopy_extinction_winter;
      World world(map, scenario(season), params);
      Rng rng(5);
      const int n = 20000;
      int hits = 0;
      double depth_sum = 0.0;
      for (int i = 0; i < n; ++i) {
        const auto hit = world.castRay({0, b, 1.5}, horizontal(0.0), 8.0, rng);
        if (hit.kind == HitKind::kNone) continue;
        ASSERT_EQ(hit.kind, HitKind::kCanopy);
        ASSERT_GE(hit.range, entry - 1e-9);
        ASSERT_LE(hit.range, entry + L + 1e-9);
        ++hits;
        depth_sum += hit.range - entry;
      }
      const double p = 1.0 - std::exp(-k * L);
      EXPECT_NEAR(static_cast<double>(hits) / n, p, binomial4(p, n))
          << "R " << R << (season == Season::kSummer ? " summer" : " winter");
      // Depth of the stops: exponential truncated at L; mean 1/k - L e^{-kL} / (1 - e^{-kL}),
      // checked to 4 standard errors, bounding the sd by that of the untruncated exponential
      // (1/k) and by that of any law on [0, L] (L/2).
      const double mean = 1.0 / k - L * std::exp(-k * L) / (1.0 - std::exp(-k * L));
      const double sd_bound = std::min(1.0 / k, L / 2.0);
      EXPECT_NEAR(depth_sum / hits, mean, 4.0 * sd_bound / std::sqrt(hits));
    }
}

TEST(World, WinterLetsMoreRaysThroughARowThanSummer) {
  // A row of canopies (radius 1, every 1.5 m) crossed perpendicularly at 1.5 m height.
  const auto map = load("rows:\n" + row("a", {4, -10}, {4, 10}, 1.5, 0.08, 1.0, 0.5, 3.0));
  auto through = [&](Season s) {
    World world(map, scenario(s));
    Rng rng(6);
    int passed = 0;
    for (int i = 0; i < 2000; ++i) {
      const double y = -5.0 + 10.0 * i / 2000.0;
      if (world.castRay({0, y, 1.5}, horizontal(0.0), 8.0, rng).kind == HitKind::kNone) ++passed;
    }
    return passed;
  };
  const int summer = through(Season::kSummer), winter = through(Season::kWinter);
  // Every ray crosses at least 1.73 m of foliage (the thinnest place: 0.5 m off a tree,
  // where the neighbour's canopy just ends). Summer: <= exp(-2.5 * 1.73) = 1.3 % pass; winter
  // (k = 0.25): ~60 % pass, less the ~11 % stopped by the trunks (0.16 m every 1.5 m).
  EXPECT_LT(summer, 0.10 * 2000);
  EXPECT_GT(winter, 0.45 * 2000);
  EXPECT_GT(winter, 5 * summer);
}

TEST(World, FenceIsPorousWithItsHitProbabilityAndHedgeIsThick) {
  const auto map = load(kFarRow +
                        "structures:\n"
                        "  - {type: fence, points: [[4.0, -20.0], [4.0, 20.0]], height: 1.2}\n"
                        "  - {type: hedge, points: [[-6.0, -20.0], [-6.0, 20.0]], height: 2.5}\n");
  WorldParams params;
  World world(map, scenario(), params);
  Rng rng(7);
  const int n = 8000;
  int fence_hits = 0, hedge_hits = 0;
  for (int i = 0; i < n; ++i) {
    const double a = -0.8 + 1.6 * i / n;  // +-46 deg
    const auto hit = world.castRay({0, 0, 0.5}, horizontal(a), 8.0, rng);
    if (hit.kind != HitKind::kNone) {
      ASSERT_EQ(hit.kind, HitKind::kStructure);
      ASSERT_NEAR(hit.range, 4.0 / std::cos(a), 1e-9);
      ++fence_hits;
    }
    // The hedge, 6 m away on the other side, 0.8 m thick: stops within its thickness.
    const auto h = world.castRay({0, 0, 0.5}, horizontal(M_PI), 8.0, rng);
    if (h.kind != HitKind::kNone) {
      ASSERT_EQ(h.kind, HitKind::kStructure);
      ASSERT_GE(h.range, 5.6 - 1e-9);
      ASSERT_LE(h.range, 6.4 + 1e-9);
      ++hedge_hits;
    }
  }
  const double pf = params.fence_hit_probability;
  EXPECT_NEAR(static_cast<double>(fence_hits) / n, pf, binomial4(pf, n));
  const double ph = 1.0 - std::exp(-params.hedge_extinction * 0.8);
  EXPECT_NEAR(static_cast<double>(hedge_hits) / n, ph, binomial4(ph, n));
  // Over the fence (1.2 m) nothing.
  EXPECT_EQ(world.castRay({0, 0, 1.5}, horizontal(0.0), 8.0, rng).kind, HitKind::kNone);
}

TEST(World, PeopleAppearAtTheirStartAndWalkTheirPath) {
  Scenario s = scenario();
  ActorSpec person;
  person.type = ActorSpec::Type::kPerson;
  person.path = {{5.0, -2.0}, {5.0, 2.0}, {8.0, 2.0}};
  person.speed = 1.0;
  person.start = 10.0;
  s.actors.push_back(person);
  WorldParams params;
  World world(load(kFarRow), s, params);
  Rng rng(8);
  const double r = params.person_radius;
  world.setTime(5.0);
  ASSERT_EQ(world.actors().size(), 1u);
  EXPECT_FALSE(world.actors()[0].present);
  EXPECT_EQ(world.castRay({0, -2, 1.0}, horizontal(0.0), 8.0, rng).kind, HitKind::kNone);
  world.setTime(10.0);  // appears on the first path point
  EXPECT_TRUE(world.actors()[0].present);
  EXPECT_NEAR(world.castRay({0, -2, 1.0}, horizontal(0.0), 8.0, rng).range, 5.0 - r, 1e-9);
  world.setTime(12.0);  // 2 m along: at (5, 0)
  EXPECT_NEAR(world.actors()[0].centre.x(), 5.0, 1e-12);
  EXPECT_NEAR(world.actors()[0].centre.y(), 0.0, 1e-12);
  auto hit = world.castRay({0, 0, 1.0}, horizontal(0.0), 8.0, rng);
  EXPECT_EQ(hit.kind, HitKind::kPerson);
  EXPECT_NEAR(hit.range, 5.0 - r, 1e-9);
  EXPECT_EQ(world.castRay({0, -2, 1.0}, horizontal(0.0), 8.0, rng).kind, HitKind::kNone);
  // Taller than the person (1.75 m): nothing.
  EXPECT_EQ(world.castRay({0, 0, 1.9}, horizontal(0.0), 8.0, rng).kind, HitKind::kNone);
  world.setTime(15.5);  // 5.5 m along: 4 m up the first leg, 1.5 m along the second
  EXPECT_NEAR(world.actors()[0].centre.x(), 6.5, 1e-12);
  EXPECT_NEAR(world.actors()[0].centre.y(), 2.0, 1e-12);
  world.setTime(100.0);  // stays at the last point (8, 2)
  EXPECT_NEAR(world.actors()[0].centre.x(), 8.0, 1e-12);
  EXPECT_NEAR(world.actors()[0].centre.y(), 2.0, 1e-12);
  hit = world.castRay({0, 2, 1.0}, horizontal(0.0), 10.0, rng);
  EXPECT_EQ(hit.kind, HitKind::kPerson);
  EXPECT_NEAR(hit.range, 8.0 - r, 1e-9);
}

TEST(World, ActorsAreGoneFromTheirEnd) {
  Scenario s = scenario();
  ActorSpec box;
  box.type = ActorSpec::Type::kBox;
  box.position = {4.0, 1.0};
  box.size = {1.0, 2.0, 1.0};
  box.start = 5.0;
  box.end = 30.0;
  s.actors.push_back(box);
  World world(load(kFarRow), s);
  Rng rng(9);
  world.setTime(29.99);
  EXPECT_EQ(world.castRay({0, 1, 0.5}, horizontal(0.0), 8.0, rng).kind, HitKind::kBox);
  world.setTime(30.0);  // taken away: [start, end)
  EXPECT_FALSE(world.actors()[0].present);
  EXPECT_EQ(world.castRay({0, 1, 0.5}, horizontal(0.0), 8.0, rng).kind, HitKind::kNone);
}

TEST(World, BoxesArePresentFromTheirStart) {
  Scenario s = scenario();
  ActorSpec box;
  box.type = ActorSpec::Type::kBox;
  box.position = {4.0, 1.0};
  box.size = {1.0, 2.0, 1.0};
  box.start = 20.0;
  s.actors.push_back(box);
  World world(load(kFarRow), s);
  Rng rng(9);
  world.setTime(10.0);
  EXPECT_EQ(world.castRay({0, 1, 0.5}, horizontal(0.0), 8.0, rng).kind, HitKind::kNone);
  world.setTime(20.0);
  auto hit = world.castRay({0, 1, 0.5}, horizontal(0.0), 8.0, rng);
  EXPECT_EQ(hit.kind, HitKind::kBox);
  EXPECT_NEAR(hit.range, 3.5, 1e-9);
  // Side face at y = 0 (half width 1), seen along +y from (4.2, -3).
  hit = world.castRay({4.2, -3, 0.5}, horizontal(M_PI / 2), 8.0, rng);
  EXPECT_NEAR(hit.range, 3.0, 1e-9);
  // Above its 1 m top, or beside it: nothing.
  EXPECT_EQ(world.castRay({0, 1, 1.1}, horizontal(0.0), 8.0, rng).kind, HitKind::kNone);
  EXPECT_EQ(world.castRay({0, 2.1, 0.5}, horizontal(0.0), 8.0, rng).kind, HitKind::kNone);
  EXPECT_NEAR(world.actors()[0].half_size.z(), 0.5, 1e-12);
}

TEST(World, DownwardRayHitsTheSlopedGroundAtTheAnalyticDistance) {
  WorldParams params;
  params.ground_slope_x = 0.05;
  params.ground_slope_y = -0.02;
  World world(load(kFarRow), scenario(), params);
  EXPECT_NEAR(world.groundHeight({10.0, 5.0}), 0.5 - 0.1, 1e-12);
  Rng rng(10);
  // From (0, 0, 2) down 30 deg toward +x: 2 - t sin30 = 0.05 t cos30.
  const double e = M_PI / 6;
  const Eigen::Vector3d d(std::cos(e), 0.0, -std::sin(e));
  auto hit = world.castRay({0, 0, 2}, d, 20.0, rng);
  EXPECT_EQ(hit.kind, HitKind::kGround);
  EXPECT_NEAR(hit.range, 2.0 / (std::sin(e) + 0.05 * std::cos(e)), 1e-9);
  // Horizontal toward +x at 1 m above the origin: the ground rises to 1 m at x = 20.
  hit = world.castRay({0, 0, 1}, horizontal(0.0), 30.0, rng);
  EXPECT_EQ(hit.kind, HitKind::kGround);
  EXPECT_NEAR(hit.range, 20.0, 1e-9);
  // Downhill (-x) the ground falls away: nothing within range, +Inf.
  hit = world.castRay({0, 0, 1}, horizontal(M_PI), 30.0, rng);
  EXPECT_EQ(hit.kind, HitKind::kNone);
  EXPECT_TRUE(std::isinf(hit.range) && hit.range > 0.0);
}

TEST(World, SkyVisibilityOpenAndUnderADenseSummerCanopy) {
  const auto map = load("rows:\n" + row("a", {0, -20}, {0, 20}, 1.25, 0.09, 1.1, 0.5, 3.0));
  World summer(map, scenario(Season::kSummer));
  World winter(map, scenario(Season::kWinter));
  // Far from the row: open sky.
  EXPECT_DOUBLE_EQ(summer.skyVisibility({30.0, 0.0}, 2.6), 1.0);
  // Above the canopy top (3 m): open sky too.
  EXPECT_DOUBLE_EQ(summer.skyVisibility({0.0, 0.0}, 3.5), 1.0);
  // Antenna at 2.6 m in the row under the canopy: every direction crosses >= 0.4 m of foliage,
  // transmission <= exp(-2.5 * 0.4) = 0.37 even straight up.
  const double under = summer.skyVisibility({0.0, 0.0}, 2.6);
  EXPECT_LT(under, 0.5);
  EXPECT_GT(under, 0.0);
  EXPECT_GT(winter.skyVisibility({0.0, 0.0}, 2.6), under + 0.3);
  // Deterministic: no rng involved.
  EXPECT_DOUBLE_EQ(summer.skyVisibility({0.0, 0.0}, 2.6), under);

  // Beside a 4 m hedge, 1 m away: the low sky on its side is gone, the rest is open.
  World hedge(load(kFarRow + "structures:\n  - {type: hedge, points: [[1.0, -50.0], [1.0, 50.0]],"
                             " height: 4.0}\n"),
              scenario());
  const double beside = hedge.skyVisibility({0.0, 0.0}, 2.6);
  EXPECT_LT(beside, 0.9);
  EXPECT_GT(beside, 0.5);

  // For information: the default map, antenna at 2.6 m, summer.
  const auto dm =
      OrchardMap::loadFile(std::string(ORCHARD_REPO_DIR) + "/maps/default_orchard.yaml");
  World d(dm, scenario(Season::kSummer));
  std::cout << "[ info ] sky visibility: dense lane " << d.skyVisibility({2.25, 40.0}, 2.6)
            << ", sparse lane " << d.skyVisibility({32.5, 40.0}, 2.6) << ", cherry lane "
            << d.skyVisibility({65.5, 40.0}, 2.6) << ", under a dense row "
            << d.skyVisibility({0.0, 40.0}, 2.6) << ", by the hedge "
            << d.skyVisibility({89.0, 40.0}, 2.6) << ", headland "
            << d.skyVisibility({10.0, -7.0}, 2.6) << std::endl;
}

TEST(World, SameSeedSameRays) {
  const auto map =
      OrchardMap::loadFile(std::string(ORCHARD_REPO_DIR) + "/maps/default_orchard.yaml");
  World world(map, scenario());
  auto run = [&](std::uint64_t seed) {
    Rng rng(seed);
    std::vector<double> r;
    for (int i = 0; i < 500; ++i) {
      const double a = -M_PI / 2 + M_PI * i / 500;
      r.push_back(world.castRay({2.25, 10.0, 1.5}, horizontal(a + M_PI / 2), 15.0, rng).range);
    }
    return r;
  };
  EXPECT_EQ(run(11), run(11));
  EXPECT_NE(run(11), run(12));  // porous canopies: a different seed changes some ranges
}

TEST(World, RejectsBadParameters) {
  WorldParams p;
  p.fence_hit_probability = 1.5;
  try {
    World w(load(kFarRow), scenario(), p);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fence_hit_probability = 1.5"), std::string::npos)
        << e.what();
  }
}
