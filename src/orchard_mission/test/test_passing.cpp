// Passing beside what stands: the clearance model c(v) = min_clearance + step_speed * (reaction +
// v / deceleration) and its check along a straight path against obstacle cells (0.2 m grid,
// footprint 2.8 m ahead / 0.8 m behind / 0.9 m half width of base_link).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "minimal_rules.hpp"
#include "orchard_common/data_file.hpp"
#include "orchard_map/orchard_map.hpp"
#include "orchard_mission/obstacle_cells.hpp"
#include "orchard_mission/passing.hpp"
#include "orchard_mission/rules.hpp"

namespace om = orchard_mission;

namespace {

const orchard_map::OrchardMap& defaultMap() {
  static const auto map = orchard_map::OrchardMap::loadFile(std::string(ORCHARD_REPO_DIR) +
                                                            "/maps/default_orchard.yaml");
  return map;
}

// Far outside the orchard (nothing mapped): a straight path north from (500, 500), 40 m.
constexpr double kX = 500.0, kY = 500.0;
om::Path lane() {
  om::PathBuilder b({kX, kY, M_PI / 2.0});
  b.piece(40.0, 0.0);
  return b.take();
}

// One cell centred `lateral` m east of the path at y = kY + along: its square is
// lateral - 0.9 - 0.1 m from the footprint's side while beside it.
om::ObstacleCells cellBeside(double lateral, double along) {
  om::ObstacleCells cells(defaultMap());
  cells.update({Eigen::Vector3d(kX + lateral, kY + along, 0.5)});
  return cells;
}

}  // namespace

TEST(Passing, SpeedForInvertsTheClearance) {
  const om::PassingParams p;  // 0.05 m, 0.35 m/s, 0.6 s, 0.8 m/s^2, min 0.15 m/s
  for (double v = p.min_speed; v <= 3.0; v += 0.05)
    EXPECT_NEAR(p.speedFor(p.clearance(v)), v, 1e-9) << v;
  EXPECT_DOUBLE_EQ(p.speedFor(p.clearance(p.min_speed) - 1e-6), 0.0) << "closer: in the way";
  EXPECT_EQ(p.speedFor(std::numeric_limits<double>::infinity()),
            std::numeric_limits<double>::infinity());
  // the room a standing person (<= 0.35 m/s) covers while the tractor at 1.5 m/s reacts (0.6 s)
  // and brakes (1.875 s): 0.87 m, plus 0.05 m
  EXPECT_NEAR(p.clearance(1.5), 0.05 + 0.35 * (0.6 + 1.5 / 0.8), 1e-12);
}

TEST(Passing, TheCapBrakesToThePassingSpeedByTheObstacle) {
  const om::PassingParams p;
  const double d = 0.6, vp = p.speedFor(d);
  EXPECT_DOUBLE_EQ(p.capAt(d, 0.0), vp);
  for (double ahead : {0.5, 2.0, 5.0, 12.0}) {
    const double v = p.capAt(d, ahead);
    EXPECT_GT(v, vp);
    // reaction at v, then braking at the deceleration, ends at vp exactly `ahead` m later
    EXPECT_NEAR(v * p.reaction + (v * v - vp * vp) / (2.0 * p.deceleration), ahead, 1e-9);
  }
}

TEST(Passing, APersonBesideTheLaneIsPassedSlowlyNotWaitedFor) {
  const om::PassingParams p;
  const om::Footprint fp;
  const om::Path path = lane();
  // 0.5 m between the footprint's side and the cell's square, 10 m ahead of base_link
  const om::ObstacleCells cells = cellBeside(0.9 + 0.1 + 0.5, 10.0);
  EXPECT_FALSE(cells.footprintCollides({kX, kY + 10.0, M_PI / 2}, fp)) << "beside, not in the way";
  const om::PassingStatus beside = om::assessPassing(path, 10.0, 22.0, cells, fp, p, 0.2);
  EXPECT_FALSE(beside.blocked_s.has_value());
  EXPECT_NEAR(beside.clearance, 0.5, 1e-9);
  EXPECT_NEAR(beside.speed_cap, p.speedFor(0.5), 1e-9) << "alongside: the passing speed";
  EXPECT_GT(beside.speed_cap, p.min_speed);
  EXPECT_LT(beside.speed_cap, 1.0) << "slowly";
  // Approaching from 10 m back: the front (2.8 m) reaches its square at s = 7.1, so at s = 0 the
  // cap lets the tractor brake to the passing speed over 7.1 m; farther ahead no cap that matters.
  const om::PassingStatus approach = om::assessPassing(path, 0.0, 12.0, cells, fp, p, 0.2);
  EXPECT_NEAR(approach.speed_cap, p.capAt(0.5, 7.1), 0.05);
  // 25 m ahead, looking 6 m ahead: the front stays 16 m short of it -- no limit that matters
  const om::PassingStatus far =
      om::assessPassing(path, 0.0, 6.0, cellBeside(0.9 + 0.1 + 0.5, 25.0), fp, p, 0.2);
  EXPECT_GT(far.clearance, 15.0);
  EXPECT_GT(far.speed_cap, 4.0);
}

TEST(Passing, CloserThanTheSlowestPassIsInTheWay) {
  const om::PassingParams p;
  const om::Footprint fp;
  const double margin = p.clearance(p.min_speed);  // 0.33 m
  om::ObstacleCells cells = cellBeside(0.9 + 0.1 + 0.25, 10.0);
  const om::PassingStatus st = om::assessPassing(lane(), 0.0, 12.0, cells, fp, p, 0.2);
  ASSERT_TRUE(st.blocked_s.has_value());
  EXPECT_NEAR(*st.blocked_s, 10.0 - fp.front - std::sqrt(margin * margin - 0.25 * 0.25), 0.25)
      << "first s where the footprint comes within the margin";
  // the collision checks (path check, avoidance planning) keep the same margin
  const om::Pose2 alongside{kX, kY + 10.0, M_PI / 2};
  EXPECT_FALSE(cells.footprintCollides(alongside, fp));
  cells.setMargin(margin);
  EXPECT_TRUE(cells.footprintCollides(alongside, fp));
  // and a cell 1.5 m beside never limits below the headland's 2.5 m/s
  const om::PassingStatus wide =
      om::assessPassing(lane(), 0.0, 12.0, cellBeside(0.9 + 0.1 + 1.5, 10.0), fp, p, 0.2);
  EXPECT_GT(wide.speed_cap, 2.5);
}

TEST(Passing, TheRulesBlockIsValidated) {
  const std::string base = orchard_mission_test::kMinimalRules;
  const om::Rules r =
      om::Rules::loadString(base + "passing: {min_clearance: 0.1, min_speed: 0.2}\n", "rules.yaml");
  ASSERT_TRUE(r.passing().has_value());
  EXPECT_DOUBLE_EQ(r.passing()->min_clearance, 0.1);
  EXPECT_DOUBLE_EQ(r.passing()->min_speed, 0.2);
  EXPECT_FALSE(om::Rules::loadString(base, "rules.yaml").passing().has_value());
  try {
    om::Rules::loadString(base + "passing: {min_clearance: -0.1, min_speed: 0.2}\n",
                          "bad_rules.yaml");
    FAIL() << "negative clearance accepted";
  } catch (const orchard_common::DataFileError& e) {
    EXPECT_EQ(e.file(), "bad_rules.yaml");
    EXPECT_NE(e.field().find("min_clearance"), std::string::npos) << e.what();
  }
  EXPECT_THROW(om::Rules::loadString(base + "passing: {min_clearance: 0.1, speed: 1}\n", "r.yaml"),
               orchard_common::DataFileError);
  om::PassingParams bad;
  bad.deceleration = 0.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Passing, RememberedCellsCountLikeSeenOnes) {
  // A cell inserted by centre (the nodelet's memory of what stood beside the tractor, out of the
  // sensors' view) is the cell containing it, once.
  om::ObstacleCells cells(defaultMap());
  EXPECT_TRUE(cells.insert({kX + 1.5, kY + 10.03}));
  EXPECT_FALSE(cells.insert({kX + 1.52, kY + 10.05})) << "same 0.2 m cell";
  EXPECT_EQ(cells.size(), 1u);
  EXPECT_TRUE(cells.occupied(kX + 1.45, kY + 10.1));
  const om::PassingStatus st =
      om::assessPassing(lane(), 10.0, 12.0, cells, om::Footprint{}, om::PassingParams{}, 0.2);
  EXPECT_LT(st.speed_cap, 1.0);
}

TEST(Passing, ARouteStartsWhereTheTractorStands) {
  om::ObstacleCells cells(defaultMap());
  cells.setMargin(0.33);
  cells.insert({kX + 0.5, kY + 1.0});  // under the footprint at (kX, kY) heading north
  cells.insert({kX + 0.2, kY + 9.0});  // 6 m ahead of its front
  const om::ObstacleCells rest = cells.without({kX, kY, M_PI / 2}, om::Footprint{}, 0.33);
  EXPECT_EQ(rest.size(), 1u);
  EXPECT_TRUE(rest.occupied(kX + 0.2, kY + 9.0));
  EXPECT_DOUBLE_EQ(rest.margin(), 0.33);
}

TEST(Passing, TheOwnCourseCatchesWhatTheTrackingErrorBringsIn) {
  // A cell 1.5 m left of a northbound tractor's centre line, 4 m ahead of base_link: clear of
  // the straight course; turning left at R = 4.5 m the footprint sweeps into it within 3 m.
  om::ObstacleCells cells = cellBeside(-1.5, 4.0);
  const om::Pose2 pose{kX, kY, M_PI / 2};
  const om::Footprint fp;
  EXPECT_FALSE(om::courseCollision(cells, pose, 0.0, 3.0, false, fp).has_value());
  const auto hit = om::courseCollision(cells, pose, 1.0 / 4.5, 3.0, false, fp);
  ASSERT_TRUE(hit.has_value());
  EXPECT_GT(*hit, 0.0);
  EXPECT_LT(*hit, 3.0);
  EXPECT_FALSE(om::courseCollision(cells, pose, 1.0 / 4.5, 3.0, true, fp).has_value())
      << "backing away from it";
}
