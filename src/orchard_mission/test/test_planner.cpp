// Planner: collision checking, headland turns (collision free, curvature-bounded, forward only
// with a trailer), the mission path, avoidance around an obstacle in the headland and none
// when blocked; planning time per headland turn on the default map.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "orchard_mission/mission.hpp"
#include "orchard_mission/obstacle_cells.hpp"
#include "orchard_mission/planner.hpp"

namespace om = orchard_mission;
using orchard_map::OrchardMap;

namespace {

const OrchardMap& defaultMap() {
  static const OrchardMap map =
      OrchardMap::loadFile(std::string(ORCHARD_REPO_DIR) + "/maps/default_orchard.yaml");
  return map;
}

// Curvature tolerance: the analytic samples carry exactly +-1/R; 1e-9 for rounding.
constexpr double kCurvTol = 1e-9;

// Geometric curvature from the sampled poses (heading change per arc length), independent of
// the stored curvature field: checks the curve really has radius >= R_min. Tolerance: the
// 0.1 m samples of an arc give the exact heading change, so 1 % covers interpolation.
double maxGeometricCurvature(const om::Path& p) {
  double k = 0.0;
  for (std::size_t i = 1; i < p.points.size(); ++i) {
    const double ds = p.points[i].s - p.points[i - 1].s;
    if (ds < 1e-6) continue;
    const double dyaw = std::remainder(p.points[i].yaw - p.points[i - 1].yaw, 2.0 * M_PI);
    k = std::max(k, std::abs(dyaw) / ds);
  }
  return k;
}

void expectPoseNear(const om::Pose2& a, const om::Pose2& b, const char* what) {
  EXPECT_NEAR(a.x, b.x, 0.01) << what;
  EXPECT_NEAR(a.y, b.y, 0.01) << what;
  EXPECT_NEAR(std::remainder(a.yaw - b.yaw, 2.0 * M_PI), 0.0, 0.01) << what;
}

// Straight path east through the south headland (y = -7), x from 0 to 60.
om::Path headlandStraight() {
  om::PathBuilder b({0.0, -7.0, 0.0}, 0.1);
  b.piece(60.0, 0.0);
  return b.take();
}

}  // namespace

TEST(Planner, FootprintCollisionWithRowsAndStructures) {
  om::TractorSpec t;
  om::Planner planner(defaultMap(), t);
  // Lane centre of d01|d02 (2.25 m from each row; half width 0.9 + clearance 0.3 + trunk 0.09
  // = 1.29 m < 2.25 m): free.
  EXPECT_FALSE(planner.collides({2.25, 45.0, M_PI / 2}));
  // Across the lane (yaw 0): the 3.6 m footprint reaches the row at x = 4.5.
  EXPECT_TRUE(planner.collides({2.25, 45.0, 0.0}));
  // 0.9 m from row d02 (x = 4.5): 0.9 + ... the side is on the row line.
  EXPECT_TRUE(planner.collides({3.6, 45.0, M_PI / 2}));
  // In the headland, free; on the fence (x = -10), not.
  EXPECT_FALSE(planner.collides({10.0, -7.0, 0.0}));
  EXPECT_TRUE(planner.collides({-10.5, -7.0, M_PI / 2}));
  // Obstacle query: a disc in front of the tractor.
  om::DiscObstacles obs({{{12.0, -7.0}, 0.3}});
  planner.setObstacles(&obs);
  EXPECT_TRUE(planner.collides({10.0, -7.0, 0.0}));    // front at 12.8 covers the disc
  EXPECT_FALSE(planner.collides({10.0, -7.0, M_PI}));  // facing away: rear at 9.2
  // The sampled default of ObstacleQuery agrees with the exact disc test.
  struct Sampled : om::ObstacleQuery {
    om::DiscObstacles d{{{{12.0, -7.0}, 0.3}}};
    bool occupied(double x, double y) const override { return d.occupied(x, y); }
    double resolution() const override { return 0.05; }
  } sampled;
  for (double x = 8.0; x < 12.0; x += 0.25) {
    const om::Pose2 p{x, -7.0, 0.0};
    EXPECT_EQ(sampled.footprintCollides(p, planner.footprint()),
              obs.footprintCollides(p, planner.footprint()))
        << x;
  }
}

TEST(Planner, HeadlandTurnsOfTheDefaultMissionTrailerAndNot) {
  const auto& map = defaultMap();
  for (bool trailer : {true, false}) {
    om::TractorSpec t;
    t.trailer = trailer;
    om::Planner planner(map, t);
    const auto mission = om::defaultMission(map, t);
    double total_ms = 0.0, max_ms = 0.0;
    int turns = 0;
    for (const auto& task : mission.tasks) {
      if (task.type != om::TaskType::kTurn) continue;
      const auto& a = mission.tasks[task.from_task];
      const auto& b = mission.tasks[task.to_task];
      const auto& la = map.lanes()[a.lane];
      const auto& lb = map.lanes()[b.lane];
      const auto t0 = std::chrono::steady_clock::now();
      bool sampled = true;
      const auto path =
          planner.headlandTurn(la, a.forward, lb, b.forward, mission.lead_in, &sampled);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      total_ms += ms;
      max_ms = std::max(max_ms, ms);
      ++turns;
      ASSERT_TRUE(path.has_value()) << task.name;
      EXPECT_FALSE(sampled) << task.name;  // the open headland needs no sampling
      EXPECT_FALSE(planner.pathCollides(*path)) << task.name;
      EXPECT_LE(path->maxCurvature(), 1.0 / t.min_turning_radius + kCurvTol) << task.name;
      EXPECT_LE(maxGeometricCurvature(*path), 1.01 / t.min_turning_radius) << task.name;
      if (trailer) EXPECT_FALSE(path->hasReverse()) << task.name;
      expectPoseNear(path->points.front().pose(), om::laneExit(la, a.forward, mission.lead_in),
                     "turn start");
      expectPoseNear(path->points.back().pose(), om::laneEntry(lb, b.forward, mission.lead_in),
                     "turn end");
      // The turn stays in the headland: no point between the rows' extents.
      for (const auto& p : path->points) {
        EXPECT_TRUE(p.y < 0.0 || p.y > 70.0) << task.name << " at " << p.x << " " << p.y;
      }
    }
    std::printf("[ figures  ] headland turns (%s): %d, planning mean %.2f ms, max %.2f ms\n",
                trailer ? "Dubins, trailer" : "Reeds-Shepp", turns, total_ms / turns, max_ms);
    // Target 50 ms per turn (brief); 4x margin for a loaded 2-core machine.
    EXPECT_LE(max_ms, 200.0);
  }
}

// A headland too shallow for a forward-only (trailer) turn between adjacent lanes: rows end at
// y = 40, the mapped headland ends at y = 46, the planner's geofence 1.5 m beyond it. Without the
// fence the planner's turn is a loop far out of the mapped area (what happened on a layout nobody
// tuned for); with it there is no turn, and the mission path says which one -- a halt inside
// the fence, not a detour.
TEST(Planner, NoTurnLeavesTheGeofence) {
  const auto map = OrchardMap::loadString(R"(name: shallow
datum: {utm_zone: 32, hemisphere: N, easting: 700000.0, northing: 6170000.0}
rows:
  - {id: a, start: [0.0, 0.0], end: [0.0, 40.0], tree_spacing: 2.0, trunk_radius: 0.1,
     canopy_radius: 0.6, canopy_height: [0.5, 2.5]}
  - {id: b, start: [3.5, 0.0], end: [3.5, 40.0], tree_spacing: 2.0, trunk_radius: 0.1,
     canopy_radius: 0.6, canopy_height: [0.5, 2.5]}
  - {id: c, start: [7.0, 0.0], end: [7.0, 40.0], tree_spacing: 2.0, trunk_radius: 0.1,
     canopy_radius: 0.6, canopy_height: [0.5, 2.5]}
zones:
  - {label: headland, polygon: [[-20, -25], [27, -25], [27, 0], [-20, 0]]}
  - {label: dense_trees, polygon: [[-1.75, 0], [8.75, 0], [8.75, 40], [-1.75, 40]]}
  - {label: headland, polygon: [[-1.75, 40], [8.75, 40], [8.75, 46], [-1.75, 46]]}
)",
                                          "shallow.yaml");
  om::TractorSpec t;
  t.trailer = true;
  ASSERT_EQ(map.lanes().size(), 2u);
  const auto& la = map.lanes()[0];
  const auto& lb = map.lanes()[1];
  om::PlannerParams unfenced;
  unfenced.geofence_margin = -1.0;
  om::Planner free_planner(map, t, unfenced);
  const auto loop = free_planner.headlandTurn(la, true, lb, false, 2.0);
  ASSERT_TRUE(loop.has_value()) << "without a fence the turn exists";
  om::Planner fenced(map, t);
  ASSERT_NE(fenced.geofence(), nullptr);
  double beyond = 0.0;
  for (const auto& p : loop->points)
    beyond = std::max(beyond, fenced.geofence()->outside({p.x, p.y}));
  std::printf("[ figures  ] unfenced turn goes %.1f m beyond the geofence\n", beyond);
  EXPECT_GT(beyond, 1.0) << "the test map must need a detour";
  const auto turn = fenced.headlandTurn(la, true, lb, false, 2.0);
  if (turn) {  // a turn that fits is fine; one that leaves is not
    for (const auto& p : turn->points)
      ASSERT_FALSE(fenced.outsideGeofence(p.pose())) << p.x << " " << p.y;
  }
  EXPECT_FALSE(turn.has_value()) << "a forward-only turn of 3.5 m cannot fit in 6 m + 1.5 m";
  auto mission = om::defaultMission(map, t);
  try {
    fenced.missionPath(mission);
    FAIL() << "the mission path left the geofence or found a turn that does not fit";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("turn"), std::string::npos) << e.what();
  }
  // What the mission supervisor plans: the first lane, and why it stops there.
  std::vector<double> starts;
  std::string why;
  const om::Path part = fenced.missionPath(mission, &starts, &why);
  EXPECT_EQ(starts.size(), 1u) << "only the first lane can be planned";
  EXPECT_NE(why.find(mission.tasks[1].name), std::string::npos) << why;
  EXPECT_NEAR(part.points.back().y, 40.0 + mission.lead_in, 0.05) << "ends at the lane's exit";
  for (const auto& p : part.points) ASSERT_FALSE(fenced.outsideGeofence(p.pose()));
}

class SampledTurn : public ::testing::TestWithParam<bool> {};

TEST_P(SampledTurn, AroundAnObstacleInTheHeadland) {
  const auto& map = defaultMap();
  om::TractorSpec t;
  t.trailer = GetParam();
  om::PlannerParams params;
  params.time_limit = 2.0;  // reproducibility from the iteration cap, not the clock
  // best of 8: OMPL's random stream is the process's (set once), so what earlier tests drew
  // changes this one's samples; one run in four or so of RRT (Dubins) ends in a loop
  params.restarts = 8;
  om::Planner planner(map, t, params);
  const auto& la = map.lanes()[2];  // d03|d04, south exit
  const auto& lb = map.lanes()[4];  // d05|d06, entered northwards
  const auto direct = planner.headlandTurn(la, false, lb, true, 4.0);
  ASSERT_TRUE(direct);
  // An obstacle (1.5 m radius, e.g. a parked trailer) at x = 15.75 between the apex of the
  // direct curve (y = -8.5) and that of the turn with the settling straights (y = -12.5):
  // both collide; a turn dipping deeper into the headland passes below it.
  om::DiscObstacles obs({{{15.75, -10.5}, 1.5}});
  planner.setObstacles(&obs);
  EXPECT_TRUE(planner.pathCollides(*direct));
  bool sampled = false;
  const auto t0 = std::chrono::steady_clock::now();
  const auto path = planner.headlandTurn(la, false, lb, true, 4.0, &sampled);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ figures  ] sampled headland turn (%s): %.1f ms, %.1f m (direct %.1f m)\n",
              t.trailer ? "RRT, Dubins" : "RRT-Connect, Reeds-Shepp", ms,
              path ? path->length() : 0.0, direct->length());
  ASSERT_TRUE(path.has_value());
  EXPECT_TRUE(sampled);
  EXPECT_FALSE(planner.pathCollides(*path));
  if (t.trailer) EXPECT_FALSE(path->hasReverse());
  EXPECT_LE(path->maxCurvature(), 1.0 / t.min_turning_radius + kCurvTol);
  EXPECT_LE(maxGeometricCurvature(*path), 1.01 / t.min_turning_radius);
  expectPoseNear(path->points.front().pose(), om::laneExit(la, false, 4.0), "turn start");
  expectPoseNear(path->points.back().pose(), om::laneEntry(lb, true, 4.0), "turn end");
  // No loops: a full circle of radius R adds 2 pi R = 28 m to the 22 m direct turn; the
  // detour must stay under twice the direct length.
  EXPECT_LT(path->length(), 2.0 * direct->length());
}

INSTANTIATE_TEST_SUITE_P(TrailerOrNot, SampledTurn, ::testing::Bool());

TEST(Planner, DefaultMissionPathIsCollisionFreeAndBounded) {
  om::TractorSpec t;
  t.trailer = true;
  om::Planner planner(defaultMap(), t);
  const auto mission = om::defaultMission(defaultMap(), t);
  std::vector<double> starts;
  const auto path = planner.missionPath(mission, &starts);
  ASSERT_EQ(starts.size(), mission.tasks.size());
  EXPECT_TRUE(std::is_sorted(starts.begin(), starts.end()));
  EXPECT_FALSE(planner.pathCollides(path));
  EXPECT_FALSE(path.hasReverse());
  EXPECT_LE(path.maxCurvature(), 1.0 / t.min_turning_radius + kCurvTol);
  // 15 lanes of 70-90 m + 2 * 4 m lead-in each, plus 14 turns: between 1.3 and 3 km.
  EXPECT_GT(path.length(), 1300.0);
  EXPECT_LT(path.length(), 3000.0);
  std::printf("[ figures  ] default mission path: %.0f m\n", path.length());
}

TEST(Planner, ExampleMissionPathWithOmegaTurnAndGoTo) {
  const auto mission =
      om::loadMissionFile(std::string(ORCHARD_CONFIG_DIR) + "/example_mission.yaml", defaultMap());
  om::Planner planner(defaultMap(), mission.tractor);
  const auto path = planner.missionPath(mission);
  EXPECT_FALSE(planner.pathCollides(path));
  EXPECT_FALSE(path.hasReverse());
  EXPECT_LE(path.maxCurvature(), 1.0 / mission.tractor.min_turning_radius + kCurvTol);
  expectPoseNear(path.points.back().pose(), {84.0, 88.0, -M_PI / 2}, "goto");
}

TEST(Planner, AvoidanceInTheHeadland) {
  om::TractorSpec t;
  t.trailer = true;
  om::PlannerParams params;
  params.time_limit = 2.0;
  om::Planner planner(defaultMap(), t, params);
  const om::Path current = headlandStraight();
  const om::Pose2 pose{5.0, -7.0, 0.0};  // s = 5 m
  // No obstacle: direct, to the destination 15 m ahead.
  auto res = planner.avoid(current, 5.0, pose);
  EXPECT_EQ(res.status, om::AvoidanceResult::Status::kDirect);
  EXPECT_NEAR(res.goal_s, 20.0, 1e-9);
  EXPECT_NEAR(res.path.length(), 15.0, 1e-9);
  // A person 8 m ahead on the path.
  om::DiscObstacles obs({{{13.0, -7.0}, 0.4}});
  planner.setObstacles(&obs);
  // Look-ahead check: first blocked s where the front (2.8 m) touches the 0.4 m disc.
  const auto first = planner.firstCollision(current, 5.0, 20.0);
  ASSERT_TRUE(first);
  EXPECT_NEAR(*first, 13.0 - 0.4 - 2.8, 0.2 + 1e-9);  // check_step
  EXPECT_FALSE(planner.firstCollision(current, 20.0, 40.0));
  const auto t0 = std::chrono::steady_clock::now();
  res = planner.avoid(current, 5.0, pose);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ figures  ] headland avoidance: %s in %.1f ms (sampled %d), %.1f m\n",
              om::statusName(res.status), ms, res.sampled ? 1 : 0, res.path.length());
  ASSERT_EQ(res.status, om::AvoidanceResult::Status::kAvoidance);
  EXPECT_FALSE(res.sampled);  // a via pose beside the person suffices
  EXPECT_FALSE(planner.pathCollides(res.path));
  EXPECT_FALSE(res.path.hasReverse());
  EXPECT_LE(res.path.maxCurvature(), 1.0 / t.min_turning_radius + kCurvTol);
  expectPoseNear(res.path.points.front().pose(), pose, "avoid start");
  expectPoseNear(res.path.points.back().pose(), current.at(res.goal_s).pose(), "avoid end");
  // The detour passes the person: some point is beside it (|dy| > footprint half width).
  double max_dev = 0.0;
  for (const auto& p : res.path.points) max_dev = std::max(max_dev, std::abs(p.y + 7.0));
  EXPECT_GT(max_dev, 0.9 + 0.4);
  // No loops: an S-curve out and back of radius 4.5 m is about 16 m for 15 m of progress.
  EXPECT_LT(res.path.length(), 1.5 * 15.0);
}

TEST(Planner, AStallsThoroughPlanReachesPastALongBlock) {
  // A 9 m long obstacle along the headland path from 4 m ahead (a parked trailer with its
  // tractor): the routine avoidance's destinations (10-15 m ahead) all lie in or just behind
  // it, so it finds nothing; a stall's thorough plan looks twice as far and gets past it.
  om::TractorSpec t;
  t.trailer = true;
  om::PlannerParams params;
  params.time_limit = 0.04;
  om::Planner planner(defaultMap(), t, params);
  const om::Path current = headlandStraight();
  const om::Pose2 pose{5.0, -7.0, 0.0};
  om::DiscObstacles block;
  for (double x = 12.0; x <= 21.0; x += 0.5) block.add({x, -7.0}, 0.6);
  planner.setObstacles(&block);
  const auto routine = planner.avoid(current, 5.0, pose);
  EXPECT_NE(routine.status, om::AvoidanceResult::Status::kAvoidance);
  const auto thorough = planner.avoid(current, 5.0, pose, true);
  ASSERT_EQ(thorough.status, om::AvoidanceResult::Status::kAvoidance);
  // the destination's footprint (0.8 m behind base_link) clear of the block's end (21.6 m)
  EXPECT_GT(thorough.goal_s, 21.6 + 0.8);
  EXPECT_FALSE(planner.pathCollides(thorough.path));
  expectPoseNear(thorough.path.points.back().pose(), current.at(thorough.goal_s).pose(),
                 "thorough end");
}

TEST(Planner, NoAvoidanceWhenBlocked) {
  om::TractorSpec t;
  t.trailer = true;
  om::PlannerParams params;
  params.time_limit = 2.0;
  params.max_iterations = 1500;
  om::Planner planner(defaultMap(), t, params);
  const om::Path current = headlandStraight();
  // A wall across the whole planning region (y within 8 m of the path, bounds_margin) at
  // x = 11: discs of 0.3 m every 0.4 m.
  om::DiscObstacles wall;
  for (double y = -16.0; y <= 2.0; y += 0.4) wall.add({11.0, y}, 0.3);
  planner.setObstacles(&wall);
  const auto res = planner.avoid(current, 5.0, {5.0, -7.0, 0.0});
  EXPECT_EQ(res.status, om::AvoidanceResult::Status::kNone);
  EXPECT_TRUE(res.path.empty());
}

TEST(Planner, NoRoomToAvoidInADenseLane) {
  // The crate of the default scenario in lane d04|d05 (4.5 m): the footprint centre may be
  // at most 2.25 - 0.09 - 0.3 - 0.9 = 0.96 m off the centre line, passing the crate (0.36 m
  // disc) needs 0.9 + 0.36 = 1.26 m: no avoidance path exists, whatever the rules say.
  om::TractorSpec t;
  t.trailer = true;
  om::Planner planner(defaultMap(), t);
  const auto& lane = defaultMap().lanes()[3];
  ASSERT_EQ(lane.id, "d04|d05");
  const om::Path current = om::Planner::lanePath(lane, true, 4.0);
  om::DiscObstacles crate({{{15.75, 80.0}, 0.36}});
  planner.setObstacles(&crate);
  const double s_now = 4.0 + 80.0 - 2.8 - 5.0;  // front 5 m before the crate
  const auto res = planner.avoid(current, s_now, current.at(s_now).pose());
  EXPECT_EQ(res.status, om::AvoidanceResult::Status::kNone);
}

TEST(ObstacleCells, APersonInACanopysReachIsNotCanopy) {
  // Cherry row c01 at x = 63 (canopy radius 1.4 m from 0.8 m up, trunk 0.12 m): its reach
  // with the 0.45 m margin ends 1.85 m from the row, inside lane c01|c02's tractor corridor
  // (lane centre 65.5 m, footprint half width 0.9 m: from 64.6 m). A person standing at
  // x = 64.7 is there: their legs (below the canopy's bottom) are an obstacle, the canopy
  // above them is not.
  om::ObstacleCells cells(defaultMap(), om::ObstacleCellParams{});
  EXPECT_TRUE(cells.mapped(64.7, 30.0, 1.5)) << "canopy height: canopy";
  EXPECT_FALSE(cells.mapped(64.7, 30.0, 0.4)) << "legs below the canopy are not canopy";
  EXPECT_TRUE(cells.mapped(63.1, 30.0, 0.4)) << "the trunk, at any height";
  EXPECT_EQ(cells.update({{64.7, 30.0, 0.4}, {64.7, 30.0, 1.5}, {64.8, 31.0, 2.0}}), 1u);
  om::TractorSpec t;
  EXPECT_TRUE(cells.footprintCollides({65.5, 28.0, M_PI / 2}, om::Footprint::of(t)))
      << "the tractor driving up the lane meets the person";
}

TEST(ObstacleCells, BetweenTheTrunksOfARowIsNotTheRow) {
  // Cherry row c01 at x = 63, a trunk every 2.5 m from y = 0 (radius 0.12 m), canopy from
  // 0.8 m up. A picker's legs at the tree line between two trunks are an obstacle; a point on
  // a trunk's surface is the trunk; where a tree is missing (c02, tree 10 at y = 25) there is
  // no trunk.
  om::ObstacleCells cells(defaultMap(), om::ObstacleCellParams{});
  EXPECT_FALSE(cells.mapped(63.2, 31.25, 0.4)) << "between trunks 30 and 32.5";
  EXPECT_TRUE(cells.mapped(63.15, 30.1, 0.4)) << "0.18 m from trunk 12";
  EXPECT_TRUE(cells.mapped(63.2, 31.25, 1.5)) << "the canopy above the picker";
  EXPECT_FALSE(cells.mapped(68.1, 25.0, 0.4)) << "c02 tree 10 is missing";
  EXPECT_TRUE(cells.mapped(68.1, 22.5, 0.4)) << "c02 tree 9 is not";
}

TEST(Planner, NoManoeuvreThatRejoinsInsideTheRows) {
  // The mission path straight north along x = 0; an avoidance route 1.5 m to the east that
  // comes back onto it at y = 12. Avoiding allowed south of y = 8 only (the lane's rows begin
  // there): rejoining at y = 12 is a manoeuvre in the rows; rejoining by y = 7 is not.
  om::PathBuilder b({0.0, 0.0, M_PI / 2});
  b.piece(30.0, 0.0);
  const om::Path current = b.take();
  auto route = [](double rejoin_y) {
    om::Path r;
    for (double y = 0.0; y <= rejoin_y + 3.0; y += 0.1) {
      om::PathPoint p;
      p.x = y < rejoin_y ? 1.5 * std::sin(M_PI * y / rejoin_y) : 0.0;
      p.y = y;
      r.points.push_back(p);
    }
    return r;
  };
  auto allowed = [](const om::Point2& p) { return p.y() < 8.0; };
  const auto late = om::manoeuvreWhereForbidden(route(12.0), current, 0.0, 20.0, allowed);
  ASSERT_TRUE(late.has_value());
  EXPECT_GE(late->y(), 8.0);
  EXPECT_FALSE(om::manoeuvreWhereForbidden(route(7.0), current, 0.0, 20.0, allowed).has_value())
      << "back on the path before the rows: on the path inside them is no manoeuvre";
}
