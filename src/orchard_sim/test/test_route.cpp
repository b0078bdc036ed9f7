// Default serpentine route and pure-pursuit follower on the default orchard.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include "orchard_common/geometry.hpp"
#include "orchard_map/orchard_map.hpp"
#include "orchard_sim/route.hpp"
#include "orchard_sim/tractor.hpp"

namespace orchard_sim {
namespace {

using orchard_map::Lane;
using orchard_map::OrchardMap;

const OrchardMap& defaultMap() {
  static const OrchardMap map = OrchardMap::loadFile(ORCHARD_REPO_DIR "/maps/default_orchard.yaml");
  return map;
}

const Route& defaultRoute() {
  static const Route route = makeSerpentineRoute(defaultMap(), RouteParams{});
  return route;
}

const Lane* laneById(const OrchardMap& map, const std::string& id) {
  for (const auto& l : map.lanes()) {
    if (l.id == id) return &l;
  }
  return nullptr;
}

// Menger curvature of three points: 4 * area / (a * b * c).
double curvature(const Point2& a, const Point2& b, const Point2& c) {
  const Point2 ab = b - a, bc = c - b, ca = a - c;
  const double cross = ab.x() * (-ca.y()) - ab.y() * (-ca.x());
  return 2.0 * std::abs(cross) / (ab.norm() * bc.norm() * ca.norm());
}

TEST(Route, SpacingAndStart) {
  const Route& r = defaultRoute();
  const RouteParams params;
  ASSERT_GT(r.points.size(), 1000u);
  for (std::size_t i = 1; i < r.points.size(); ++i) {
    const double d = (r.points[i].p - r.points[i - 1].p).norm();
    EXPECT_LE(d, params.spacing + 1e-6) << "at point " << i;
    EXPECT_GT(d, 1e-4) << "at point " << i;
  }
  // Starts at the south end of the westernmost lane, lead_in before the row ends.
  const Lane& first = defaultMap().lanes().front();
  EXPECT_EQ(first.id, "d01|d02");
  EXPECT_LT((r.points.front().p - (first.start - params.lead_in * first.direction())).norm(), 1e-9);
  EXPECT_EQ(r.tasks.front(), "lane d01|d02");
  // 15 lanes of 70-90 m plus headland turns: well above the lane length alone.
  double lanes_length = 0.0;
  for (const auto& l : defaultMap().lanes()) lanes_length += l.length();
  EXPECT_GT(r.length(), lanes_length);
  EXPECT_LT(r.length(), 2.5 * lanes_length);
}

TEST(Route, EveryLaneCoveredOnceOverItsFullLength) {
  const OrchardMap& map = defaultMap();
  const Route& r = defaultRoute();
  ASSERT_EQ(map.lanes().size(), 15u);
  std::map<std::string, int> lane_tasks;
  for (const auto& t : r.tasks) {
    if (t.rfind("lane ", 0) == 0) ++lane_tasks[t.substr(5)];
  }
  EXPECT_EQ(lane_tasks.size(), map.lanes().size());
  for (const auto& l : map.lanes()) {
    EXPECT_EQ(lane_tasks[l.id], 1) << l.id;
    // Centre line sampled every 0.5 m; the route must pass within 0.3 m of each sample
    // (points are 0.25 m apart on the centre line itself, so a covered sample is <= 0.125 m
    // from a route point; 0.3 m is the brief's coverage tolerance).
    const int n = static_cast<int>(l.length() / 0.5);
    for (int k = 0; k <= n; ++k) {
      const Point2 c = l.start + l.direction() * std::min(l.length(), 0.5 * k);
      double best = 1e9;
      for (const auto& p : r.points) best = std::min(best, (p.p - c).norm());
      ASSERT_LT(best, 0.3) << l.id << " at " << 0.5 * k << " m";
    }
  }
}

TEST(Route, TurnsSkipRowsAndRespectTheTurningRadius) {
  const OrchardMap& map = defaultMap();
  const Route& r = defaultRoute();
  const RouteParams params;
  int turns = 0;
  for (const auto& t : r.tasks) {
    if (t.rfind("turn ", 0) != 0) continue;
    ++turns;
    const auto arrow = t.find(" -> ");
    ASSERT_NE(arrow, std::string::npos) << t;
    const Lane* a = laneById(map, t.substr(5, arrow - 5));
    const Lane* b = laneById(map, t.substr(arrow + 4));
    ASSERT_TRUE(a && b) << t;
    const Point2 n(-a->direction().y(), a->direction().x());
    const double lateral = std::abs(n.dot(a->start - b->start));
    EXPECT_GE(lateral, 2.0 * params.turning_radius - 1e-9) << t;
  }
  EXPECT_EQ(turns, 14);
  // Curvature everywhere <= 1/R: sampled arcs of radius R give exactly 1/R; the margin
  // covers rounding only.
  double max_k = 0.0;
  for (std::size_t i = 1; i + 1 < r.points.size(); ++i) {
    max_k = std::max(max_k, curvature(r.points[i - 1].p, r.points[i].p, r.points[i + 1].p));
  }
  EXPECT_LE(max_k, 1.0 / params.turning_radius * (1.0 + 1e-6));
  EXPECT_GT(max_k, 0.99 / params.turning_radius);  // the turns do use the full radius
}

TEST(Route, StaysClearOfTheTrees) {
  // Rear-axle centre to any trunk: half the lane width (2.25 m in the dense block) in the
  // lanes; the turns run lead_in past the ends of every row they cross and must not come
  // closer than that either (2 m: half the 1.3 m track plus the 1.1 m canopy radius of the
  // dense rows, with margin).
  const OrchardMap& map = defaultMap();
  const Route& r = defaultRoute();
  double min_d = 1e9;
  for (const auto& p : r.points) {
    for (const auto& tree : map.trees()) min_d = std::min(min_d, (p.p - tree.position).norm());
  }
  EXPECT_GE(min_d, 2.0);
  // Fence (x = -10 m) and hedge (x = 90 m): at least 3 m from the rear-axle centre (half
  // the tractor's length of ~3.5 m with its front overhang, plus margin).
  double min_s = 1e9;
  for (const auto& p : r.points) {
    for (const auto& st : map.structures()) {
      for (std::size_t i = 1; i < st.points.size(); ++i) {
        min_s =
            std::min(min_s, orchard_common::distanceToSegment(p.p, st.points[i - 1], st.points[i]));
      }
    }
  }
  EXPECT_GE(min_s, 3.0);
}

TEST(Route, SprayOnlyInsideTreatmentAreaAndLanes) {
  const OrchardMap& map = defaultMap();
  const Route& r = defaultRoute();
  int spraying = 0, should_spray = 0;
  for (const auto& p : r.points) {
    const std::string& task = r.tasks.at(static_cast<std::size_t>(p.task));
    const auto lane = map.laneAt(p.p, 0.0);
    const bool in_lane = task.rfind("lane ", 0) == 0 && lane.has_value();
    const bool allowed = map.toolAllowedAt(p.p, "sprayer");
    if (p.spray) {
      ++spraying;
      EXPECT_TRUE(allowed) << p.p.transpose();
      EXPECT_TRUE(in_lane) << p.p.transpose() << " " << task;
      EXPECT_NE(map.labelAt(p.p), orchard_map::Label::kHeadland) << p.p.transpose();
    }
    if (in_lane && allowed) {
      ++should_spray;
      EXPECT_TRUE(p.spray) << p.p.transpose();
    }
  }
  // The cherry block's treatment area (x >= 60 m) holds 3 lanes (c01|c02 .. c03|c04) of
  // 70 m, sampled every 0.25 m; lane s06|c01 (x = 59 m) lies outside it.
  EXPECT_EQ(spraying, should_spray);
  EXPECT_GT(spraying, 3 * 270);
  EXPECT_LT(spraying, 3 * 290);
}

TEST(Route, SingleLaneAndCloseLanesStillCovered) {
  // Two rows 4 m apart (one lane) and three rows 4 m apart (two lanes closer than 2R: an
  // omega turn is the only way): the route must still cover every lane, curvature <= 1/R.
  const std::string text = R"(
name: small
datum: {utm_zone: 32, hemisphere: N, easting: 700000.0, northing: 6000000.0}
rows:
  - {id: a, start: [0.0, 0.0], end: [0.0, 30.0], tree_spacing: 2.0, trunk_radius: 0.1, canopy_radius: 0.8, canopy_height: [0.5, 2.5], missing_trees: []}
  - {id: b, start: [4.0, 0.0], end: [4.0, 30.0], tree_spacing: 2.0, trunk_radius: 0.1, canopy_radius: 0.8, canopy_height: [0.5, 2.5], missing_trees: []}
  - {id: c, start: [8.0, 0.0], end: [8.0, 30.0], tree_spacing: 2.0, trunk_radius: 0.1, canopy_radius: 0.8, canopy_height: [0.5, 2.5], missing_trees: []}
zones: []
treatment_areas: []
structures: []
)";
  const OrchardMap map = OrchardMap::loadString(text, "small");
  ASSERT_EQ(map.lanes().size(), 2u);
  const RouteParams params;
  const Route r = makeSerpentineRoute(map, params);
  for (const auto& l : map.lanes()) {
    for (double s = 0.0; s <= l.length(); s += 0.5) {
      const Point2 c = l.start + l.direction() * s;
      double best = 1e9;
      for (const auto& p : r.points) best = std::min(best, (p.p - c).norm());
      EXPECT_LT(best, 0.3) << l.id;
    }
  }
  for (std::size_t i = 1; i + 1 < r.points.size(); ++i) {
    EXPECT_LE(curvature(r.points[i - 1].p, r.points[i].p, r.points[i + 1].p),
              1.0 / params.turning_radius * (1.0 + 1e-6));
  }
  for (const auto& p : r.points) EXPECT_FALSE(p.spray);  // no treatment area
  // One omega turn, entirely beyond the row ends (rows span y = 0..30).
  ASSERT_EQ(r.tasks.size(), 3u);
  EXPECT_EQ(r.tasks[1], "turn a|b -> b|c");
  for (const auto& p : r.points) {
    if (p.task == 1)
      EXPECT_TRUE(p.p.y() >= 30.0 + params.lead_in - 1e-9 || p.p.y() <= -params.lead_in + 1e-9)
          << p.p.transpose();
  }
}

// Lanes of a map made of a regular block of `n` rows, `spacing` apart, plus a second block
// of 5 rows running east-west further north.
std::string gridMap(int n, double spacing) {
  std::string rows;
  auto row = [&](const std::string& id, double x0, double y0, double x1, double y1) {
    rows += "  - {id: " + id + ", start: [" + std::to_string(x0) + ", " + std::to_string(y0) +
            "], end: [" + std::to_string(x1) + ", " + std::to_string(y1) +
            "], tree_spacing: 2.0, trunk_radius: 0.1, canopy_radius: 0.8, canopy_height: [0.5, "
            "2.5], missing_trees: []}\n";
  };
  for (int i = 0; i < n; ++i) row("n" + std::to_string(i), i * spacing, 0.0, i * spacing, 40.0);
  for (int j = 0; j < 5; ++j)
    row("e" + std::to_string(j), 0.0, 80.0 + 5.0 * j, 30.0, 80.0 + 5.0 * j);
  return "name: grid\ndatum: {utm_zone: 32, hemisphere: N, easting: 700000.0, northing: "
         "6000000.0}\nrows:\n" +
         rows + "zones: []\ntreatment_areas: []\nstructures: []\n";
}

TEST(Route, LargeBlocksAndTwoDirections) {
  // 20 rows (19 lanes, more than one ordering chunk) and a perpendicular block of 4 lanes.
  const OrchardMap map = OrchardMap::loadString(gridMap(20, 4.5), "grid");
  ASSERT_EQ(map.lanes().size(), 19u + 4u);
  const RouteParams params;
  const Route r = makeSerpentineRoute(map, params);
  int lane_tasks = 0;
  for (const auto& t : r.tasks) {
    if (t.rfind("lane ", 0) == 0) ++lane_tasks;
    if (t.rfind("turn ", 0) != 0) continue;
    const auto arrow = t.find(" -> ");
    const Lane* a = laneById(map, t.substr(5, arrow - 5));
    const Lane* b = laneById(map, t.substr(arrow + 4));
    ASSERT_TRUE(a && b) << t;
    if (std::abs(a->direction().dot(b->direction())) < 0.999) continue;  // between blocks
    const Point2 nrm(-a->direction().y(), a->direction().x());
    EXPECT_GE(std::abs(nrm.dot(a->start - b->start)), 2.0 * params.turning_radius - 1e-9) << t;
  }
  EXPECT_EQ(lane_tasks, 23);
  for (const auto& l : map.lanes()) {
    for (double s = 0.0; s <= l.length(); s += 1.0) {
      const Point2 c = l.start + l.direction() * s;
      double best = 1e9;
      for (const auto& p : r.points) best = std::min(best, (p.p - c).norm());
      ASSERT_LT(best, 0.3) << l.id << " at " << s;
    }
  }
  for (std::size_t i = 1; i + 1 < r.points.size(); ++i) {
    ASSERT_LE(curvature(r.points[i - 1].p, r.points[i].p, r.points[i + 1].p),
              1.0 / params.turning_radius * (1.0 + 1e-6));
  }
}

class RouteFollowerSlip : public ::testing::TestWithParam<bool> {};

TEST_P(RouteFollowerSlip, DrivesTheWholeDefaultRouteWithinTolerance) {
  const OrchardMap& map = defaultMap();
  const Route& r = defaultRoute();
  TractorParams tp;  // GetParam(): with the default slip model (up to 4 % less yaw rate)
  if (!GetParam()) {
    tp.slip_base = 0.0;
    tp.slip_per_rad = 0.0;
    tp.lateral_slip_per_rad = 0.0;
    tp.slip_jitter = 0.0;
  }
  const Point2 p0 = r.points[0].p, p1 = r.points[1].p;
  Tractor tractor(tp, p0.x(), p0.y(), std::atan2(p1.y() - p0.y(), p1.x() - p0.x()));
  RouteFollower follower(r, tp.wheelbase, 3.0);
  std::mt19937_64 rng(1);
  const double dt = 0.05;
  double max_lane_error = 0.0, max_turn_error = 0.0;
  std::size_t last_index = 0;
  bool finished = false;
  std::set<int> tasks_seen;
  int spray_steps = 0;
  const double t_max = 1.5 * r.length() / 1.5 + 60.0;  // generous: lane speed 1.5 m/s
  for (double t = 0.0; t < t_max; t += dt) {
    const TractorState& s = tractor.state();
    const auto cmd = follower.update(s.x, s.y, s.yaw);
    ASSERT_GE(follower.progressIndex(), last_index);  // progress never goes back
    last_index = follower.progressIndex();
    tasks_seen.insert(cmd.task);
    if (cmd.spray) ++spray_steps;
    if (cmd.finished) {
      finished = true;
      break;
    }
    const std::string& task = r.tasks.at(static_cast<std::size_t>(cmd.task));
    const auto lane = map.laneAt(Point2(s.x, s.y), s.yaw);
    if (task.rfind("lane ", 0) == 0 && lane) {
      max_lane_error = std::max(max_lane_error, std::abs(lane->lateral_offset));
    } else {
      double best = 1e9;
      const std::size_t i0 = follower.progressIndex();
      for (std::size_t i = i0 > 40 ? i0 - 40 : 0; i < std::min(r.points.size(), i0 + 40); ++i) {
        best = std::min(best, (r.points[i].p - Point2(s.x, s.y)).norm());
      }
      max_turn_error = std::max(max_turn_error, best);
    }
    tractor.step(dt, cmd.speed, cmd.steering, rng);
  }
  EXPECT_TRUE(finished);
  EXPECT_EQ(follower.progressIndex(), r.points.size() - 1);
  EXPECT_EQ(tasks_seen.size(), r.tasks.size());
  EXPECT_GT(spray_steps, 0);
  // In lanes the tractor stays on the centre line: 0.15 m keeps 2 m clearance to the
  // trunks of the 4.5 m lanes for a 1.3 m track (brief's requirement).
  EXPECT_LT(max_lane_error, 0.15);
  // In the headland pure pursuit cuts the corners of the turns somewhat.
  EXPECT_LT(max_turn_error, 1.0);
  RecordProperty("max_lane_error_m", std::to_string(max_lane_error));
  RecordProperty("max_turn_error_m", std::to_string(max_turn_error));
  std::printf(
      "slip %d: route %.1f m, max lane error %.3f m, max turn error %.3f m, end at %.1f s\n",
      GetParam() ? 1 : 0, r.length(), max_lane_error, max_turn_error, tractor.state().t);
}

INSTANTIATE_TEST_SUITE_P(RouteFollower, RouteFollowerSlip, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return std::string(i.param ? "WithSlip" : "NoSlip");
                         });

}  // namespace
}  // namespace orchard_sim
