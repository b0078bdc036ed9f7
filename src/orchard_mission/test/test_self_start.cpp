#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_mission/rules.hpp"
#include "orchard_mission/self_start.hpp"

#include "minimal_rules.hpp"

using orchard_map::Label;
using namespace orchard_mission;

namespace {

// A 180-deg scan at 1 deg with every beam at `range`, mounted 1.9 m ahead of base_link.
ScanView openScan(float range = std::numeric_limits<float>::infinity()) {
  ScanView s;
  s.angle_min = -M_PI / 2;
  s.angle_increment = M_PI / 180.0;
  s.range_min = 0.1;
  s.range_max = 80.0;
  s.ranges.assign(181, range);
  s.mount_x = 1.9;
  return s;
}

}  // namespace

TEST(SelfStart, CorridorSeesWhatIsInsideTheRectangleOnly) {
  ScanView s = openScan();
  EXPECT_TRUE(corridorFree(s, 2.8, 12.0, 1.2));
  s.ranges[90] = 5.0f;  // straight ahead: x = 6.9
  EXPECT_FALSE(corridorFree(s, 2.8, 12.0, 1.2));
  EXPECT_TRUE(corridorFree(s, 2.8, 6.5, 1.2)) << "beyond the corridor's end";
  s = openScan();
  // 45 deg left at 2 m: (1.9 + 1.414, 1.414) -- outside a 1.2 m half width, inside 1.5 m.
  s.ranges[135] = 2.0f;
  EXPECT_TRUE(corridorFree(s, 2.8, 12.0, 1.2));
  EXPECT_FALSE(corridorFree(s, 2.8, 12.0, 1.5));
  s.ranges[135] = 0.05f;  // below range_min: no return
  EXPECT_TRUE(corridorFree(s, 2.8, 12.0, 1.5));
}

TEST(SelfStart, CreepsOnlyWhenSafeAndGivesUpAfterItsDistance) {
  const Rules rules = Rules::loadFile(std::string(ORCHARD_CONFIG_DIR) + "/mission_rules.yaml");
  ASSERT_TRUE(rules.selfStart());
  const SelfStartParams& p = *rules.selfStart();
  SelfStartInput in;
  in.scan_fresh = in.corridor_free = in.semantic_fresh = true;
  in.semantic = Label::kHeadland;
  auto d = selfStartStep(p, in);
  EXPECT_DOUBLE_EQ(d.speed, p.speed);
  EXPECT_LE(p.speed, 0.5) << "a creep, not a drive";
  in.corridor_free = false;
  EXPECT_EQ(selfStartStep(p, in).speed, 0.0);
  in.corridor_free = true;
  in.semantic = Label::kEndOfRow;  // a lane's entrance: in the shipped list
  EXPECT_DOUBLE_EQ(selfStartStep(p, in).speed, p.speed);
  in.semantic_fresh = false;  // semantic level on but silent: wait
  EXPECT_EQ(selfStartStep(p, in).speed, 0.0);
  in.semantic_fresh = true;
  SelfStartParams no_row_ends = p;  // a farm's rules without creep at row ends
  no_row_ends.states = {Label::kOpenField, Label::kHeadland};
  d = selfStartStep(no_row_ends, in);
  EXPECT_EQ(d.speed, 0.0);
  EXPECT_NE(d.status.find("end_of_row"), std::string::npos) << d.status;
  in.use_semantic = false;  // no semantic level: the laser decides
  EXPECT_GT(selfStartStep(no_row_ends, in).speed, 0.0);
  in.scan_fresh = false;
  EXPECT_EQ(selfStartStep(p, in).speed, 0.0);
  in.scan_fresh = true;
  in.driven = p.max_distance;
  d = selfStartStep(p, in);
  EXPECT_TRUE(d.gave_up);
  EXPECT_EQ(d.speed, 0.0);
  EXPECT_NE(d.status.find("/initialpose"), std::string::npos) << d.status;
  in.initialising = false;
  EXPECT_EQ(selfStartStep(p, in).status, "localised");
}

TEST(SelfStart, BadBlockIsAnErrorNamingTheField) {
  const std::string base = orchard_mission_test::kMinimalRules;
  EXPECT_FALSE(Rules::loadString(base, "r.yaml").selfStart());
  try {
    Rules::loadString(base +
                          "self_start: {speed: 3.0, max_distance: 8, clear_ahead: 3, "
                          "side_margin: 0.3, semantic: [headland]}\n",
                      "r.yaml");
    FAIL() << "a 3 m/s creep loaded";
  } catch (const orchard_common::DataFileError& e) {
    EXPECT_NE(std::string(e.what()).find("self_start.speed"), std::string::npos) << e.what();
  }
  try {
    Rules::loadString(base +
                          "self_start: {speed: 0.3, max_distance: 8, clear_ahead: 3, "
                          "side_margin: 0.3, semantic: [orchard]}\n",
                      "r.yaml");
    FAIL() << "an unknown state loaded";
  } catch (const orchard_common::DataFileError& e) {
    EXPECT_NE(std::string(e.what()).find("orchard"), std::string::npos) << e.what();
  }
}
