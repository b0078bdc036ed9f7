// Moving obstacles: tracking a walking person's cells, and the yield decision against the
// tractor's motion along a straight lane (1.5 m/s, footprint 2.8 m ahead / 0.8 m behind /
// 0.9 m half width of base_link, margin 0.7 m).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "orchard_mission/moving_obstacles.hpp"

namespace om = orchard_mission;

namespace {

// A person as the grid sees them: the 3 x 3 cells (0.2 m) around (x, y).
std::vector<om::Point2> person(double x, double y) {
  std::vector<om::Point2> c;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) c.emplace_back(x + 0.2 * i, y + 0.2 * j);
  return c;
}

// Straight path north from the origin, 40 m.
om::Path lane() {
  om::PathBuilder b({0.0, 0.0, M_PI / 2.0});
  b.piece(40.0, 0.0);
  return b.take();
}

// Observes a person walking from (x0, y) with velocity (vx, 0) at 10 Hz for `seconds`.
void walk(om::MovingObstacles& m, double x0, double y, double vx, double seconds, double t0 = 0.0,
          std::vector<om::Point2> extra = {}) {
  for (int k = 0; k * 0.1 <= seconds + 1e-9; ++k) {
    auto cells = person(x0 + vx * k * 0.1, y);
    cells.insert(cells.end(), extra.begin(), extra.end());
    m.update(t0 + k * 0.1, cells);
  }
}

}  // namespace

TEST(MovingObstacles, TracksAWalkingPersonsVelocity) {
  om::MovingObstacles m;
  walk(m, 6.0, 7.0, -1.2, 1.0);
  ASSERT_EQ(m.tracks().size(), 1u);
  const om::MovingTrack& t = m.tracks()[0];
  EXPECT_TRUE(t.moving);
  EXPECT_NEAR(t.velocity.x(), -1.2, 0.05);
  EXPECT_NEAR(t.velocity.y(), 0.0, 0.05);
  EXPECT_NEAR(t.centroid.x(), 4.8, 1e-9);
  EXPECT_EQ(m.movingCount(), 1u);
}

TEST(MovingObstacles, YieldsToAPersonAboutToCrossThePathAhead) {
  // The person, 4.8 m east of the lane at y = 7, walks west at 1.2 m/s. Driving on, the front
  // (2.8 m ahead) passes y = 7 - 0.7 margin at t = 2.3 s; the person reaches the footprint's
  // side + margin (1.6 m from the centre line) at t = 2.7 s and leaves at 5.3 s: conflict at
  // ~2.7 s. Standing, the footprint ends at y = 2.8 + 0.7 < 7 - 0.2: no conflict.
  om::MovingObstacles m;
  walk(m, 6.0, 7.0, -1.2, 1.0);
  const om::YieldDecision d = m.decide(lane(), 0.0, 1.5, om::Footprint{}, 1.0);
  EXPECT_EQ(d.yield, om::Yield::kHalt);
  EXPECT_TRUE(d.conflict_moving);
  EXPECT_FALSE(d.conflict_standing);
  EXPECT_NEAR(d.time, 2.5, 0.3);
  // The same person 20 m up the lane: the tractor is not there within the 6 s horizon (9 m + 2.8
  // m).
  om::MovingObstacles far;
  walk(far, 6.0, 20.0, -1.2, 1.0);
  EXPECT_EQ(far.decide(lane(), 0.0, 1.5, om::Footprint{}, 1.0).yield, om::Yield::kNone);
  // Walking away east from the lane: no conflict either.
  om::MovingObstacles away;
  walk(away, 2.0, 7.0, 1.2, 1.0);
  EXPECT_EQ(away.decide(lane(), 0.0, 1.5, om::Footprint{}, 1.0).yield, om::Yield::kNone);
}

TEST(MovingObstacles, GoesOnWhenThePersonCrossesBehind) {
  // Crossing 0.5 m behind the rear (y = -1.3): only a standing tractor would be met.
  om::MovingObstacles m;
  walk(m, 4.0, -1.3, -1.2, 1.0);
  const om::YieldDecision d = m.decide(lane(), 0.0, 1.5, om::Footprint{}, 1.0);
  EXPECT_FALSE(d.conflict_moving);
  EXPECT_TRUE(d.conflict_standing);
  EXPECT_EQ(d.yield, om::Yield::kNone);
}

TEST(MovingObstacles, StandingObstaclesAndHedgesAreNotMoving) {
  om::MovingObstacles m;
  walk(m, 0.0, 7.0, 0.0, 2.0);  // standing on the path: left to the path check
  ASSERT_EQ(m.tracks().size(), 1u);
  EXPECT_FALSE(m.tracks()[0].moving);
  EXPECT_EQ(m.decide(lane(), 0.0, 1.5, om::Footprint{}, 2.0).yield, om::Yield::kNone);
  // A 6 m long unmapped hedge whose cells flicker (its centroid jitters by 0.5 m): not a mover.
  om::MovingObstacles h;
  for (int k = 0; k <= 20; ++k) {
    std::vector<om::Point2> cells;
    const double x0 = 3.0 + (k % 2 ? 1.0 : 0.0);
    for (double x = x0; x <= x0 + 6.0; x += 0.2) cells.emplace_back(x, 5.0);
    h.update(0.1 * k, cells);
  }
  ASSERT_EQ(h.tracks().size(), 1u);
  EXPECT_FALSE(h.tracks()[0].moving);
}

TEST(MovingObstacles, TwoPeopleAreTwoTracksAndTracksExpire) {
  om::MovingObstacles m;
  walk(m, 6.0, 7.0, -1.2, 1.0, 0.0, person(-5.0, 15.0));  // one walking, one standing
  ASSERT_EQ(m.tracks().size(), 2u);
  EXPECT_EQ(m.movingCount(), 1u);
  m.update(1.3, {});
  EXPECT_EQ(m.tracks().size(), 2u);  // kept for max_age (0.6 s) without observation
  m.update(1.8, {});
  ASSERT_EQ(m.tracks().size(), 1u);  // the standing one is gone; the walker is not (blind zone)
  EXPECT_TRUE(m.tracks()[0].moving);
  // ... and is still predicted on: it crosses the lane at y = 7 -> the tractor keeps yielding
  EXPECT_EQ(m.decide(lane(), 0.0, 1.5, om::Footprint{}, 1.8).yield, om::Yield::kHalt);
  m.update(3.1, {});  // 2.1 s unseen: dropped
  EXPECT_EQ(m.tracks().size(), 0u);
  // a time jump back drops every track
  walk(m, 6.0, 7.0, -1.2, 1.0, 10.0);
  ASSERT_EQ(m.tracks().size(), 1u);
  m.update(5.0, {});
  EXPECT_EQ(m.tracks().size(), 0u);
}

TEST(MovingObstacles, ParameterErrorsNameTheField) {
  om::MovingObstacleParams p;
  p.horizon = -1.0;
  try {
    om::MovingObstacles m(p);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("horizon"), std::string::npos) << e.what();
  }
}

TEST(MovingObstacles, WhenBothConflictTheLaterConflictWins) {
  // A person walking south along the lane's centre line towards the tractor (head on, 1.2 m/s,
  // 8 m ahead at t = 1 s): standing, the front (2.8 m + 0.7 margin + the cells' 0.2 m) is met
  // after (8 - 3.7) / 1.2 = 3.6 s; driving on at 1.5 m/s after (8 - 3.7) / 2.7 = 1.6 s:
  // standing meets it later: halt.
  om::MovingObstacles m;
  for (int k = 0; k <= 10; ++k) m.update(0.1 * k, person(0.0, 9.2 - 1.2 * 0.1 * k));
  auto d = m.decide(lane(), 0.0, 1.5, om::Footprint{}, 1.0);
  EXPECT_TRUE(d.conflict_moving);
  EXPECT_TRUE(d.conflict_standing);
  EXPECT_NEAR(d.time, 1.6, 0.2);
  EXPECT_EQ(d.yield, om::Yield::kHalt);
  // Walking north ahead of the tractor, slower (0.5 m/s), 5 m ahead: standing is never met
  // (it walks away); driving on at 1.5 m/s catches up: halt (follow at a distance).
  om::MovingObstacles f;
  for (int k = 0; k <= 10; ++k) f.update(0.1 * k, person(0.0, 4.5 + 0.05 * k));
  d = f.decide(lane(), 0.0, 1.5, om::Footprint{}, 1.0);
  EXPECT_TRUE(d.conflict_moving);
  EXPECT_FALSE(d.conflict_standing);
  EXPECT_EQ(d.yield, om::Yield::kHalt);
}

TEST(MovingObstacles, SensingSpeedLimitStopsBeforeAWalker) {
  // 7.1 m seen ahead of the front (laser 8 m, 0.9 m behind the front), 0.8 m/s^2, 0.6 s
  // reaction, walker 1.4 m/s head on, 0.5 m left: 0.625 v^2 + 2.35 v - 5.76 = 0 -> 1.69 m/s.
  const double v = om::sensingSpeedLimit(7.1, 0.8, 0.6, 1.4, 0.5);
  EXPECT_NEAR(v, 1.69, 0.01);
  // Check by simulating the approach: both cover their distances, 0.5 m remain.
  const double tractor = v * 0.6 + v * v / (2.0 * 0.8);
  const double walker = 1.4 * (0.6 + v / 0.8);
  EXPECT_NEAR(7.1 - tractor - walker, 0.5, 1e-9);
  // No walker, no reaction: the plain stopping distance v^2 / 2a = range - margin.
  EXPECT_NEAR(om::sensingSpeedLimit(4.5, 0.5, 0.0, 0.0, 0.5), 2.0, 1e-9);
  // Too little range: stand still. Bad input: an error naming the values.
  EXPECT_EQ(om::sensingSpeedLimit(1.0, 0.8, 0.6, 1.4, 0.5), 0.0);
  EXPECT_THROW(om::sensingSpeedLimit(7.1, 0.0, 0.6, 1.4, 0.5), std::invalid_argument);
}
