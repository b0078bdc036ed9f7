// Mission files (validation errors name file, field and value) and the default mission.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_mission/mission.hpp"

namespace om = orchard_mission;
using orchard_common::DataFileError;
using orchard_map::OrchardMap;

namespace {

const OrchardMap& defaultMap() {
  static const OrchardMap map =
      OrchardMap::loadFile(std::string(ORCHARD_REPO_DIR) + "/maps/default_orchard.yaml");
  return map;
}

// Loads `yaml`, expects a DataFileError whose field and value are the given ones.
void expectError(const std::string& yaml, const std::string& field, const std::string& value) {
  SCOPED_TRACE(yaml);
  try {
    om::loadMissionString(yaml, "bad_mission.yaml", defaultMap());
    FAIL() << "no error for field " << field;
  } catch (const DataFileError& e) {
    EXPECT_EQ(e.file(), "bad_mission.yaml") << e.what();
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(e.value().find(value), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad_mission.yaml"), std::string::npos);
  }
}

double lateralX(const orchard_map::Lane& l) { return 0.5 * (l.start.x() + l.end.x()); }

}  // namespace

TEST(MissionFile, ValidationErrorsNameFileFieldAndValue) {
  expectError("tasks: [{lane: d01|d03}]", "tasks[0].lane", "d01|d03");  // not adjacent
  expectError("tasks: [{lane: x01|d02}]", "tasks[0].lane", "x01|d02");  // unknown row
  expectError("tasks: [{lane: d01}]", "tasks[0].lane", "d01");          // no X|Y
  expectError("tasks: [{lane: d01|d02, direction: east}]", "tasks[0].direction", "east");
  expectError("tasks: [{lane: d01|d02, direction: up}]", "tasks[0].direction", "up");
  expectError("tasks: [{lane: d01|d02, spray: [[10, 200]]}]", "tasks[0].spray[0]", "");
  expectError("tasks: [{lane: d01|d02, spray: sometimes}]", "tasks[0].spray", "sometimes");
  expectError("tasks: [{lane: d01|d02, speed: 3}]", "tasks[0].speed", "");  // unknown key
  expectError("tasks: [{turn: headland}, {lane: d01|d02}]", "tasks[0].turn", "headland");
  expectError("tasks: [{lane: d01|d02, goto: [1, 2]}]", "tasks[0]", "");
  expectError("tasks: [{goto: [1, .nan]}]", "tasks[0].goto[1]", ".nan");
  expectError("tractor: {min_turning_radius: -1}\ntasks: [{lane: d01|d02}]",
              "tractor.min_turning_radius", "-1");
  expectError("tractor: {treatment_speed: 4.0}\ntasks: [{lane: d01|d02}]",
              "tractor.treatment_speed", "4");
  expectError("tractor: {trailer: maybe}\ntasks: [{lane: d01|d02}]", "tractor.trailer", "maybe");
  expectError("tasks: []", "tasks", "");
  expectError("taks: [{lane: d01|d02}]", "taks", "");
}

TEST(MissionFile, ExampleLoadsWithTurnsInserted) {
  const auto m =
      om::loadMissionFile(std::string(ORCHARD_CONFIG_DIR) + "/example_mission.yaml", defaultMap());
  EXPECT_TRUE(m.tractor.trailer);
  // lane, turn, lane, (turn inserted), lane, goto
  ASSERT_EQ(m.tasks.size(), 6u);
  EXPECT_EQ(m.tasks[0].type, om::TaskType::kLane);
  EXPECT_EQ(m.tasks[1].type, om::TaskType::kTurn);
  EXPECT_EQ(m.tasks[3].type, om::TaskType::kTurn);
  EXPECT_EQ(m.tasks[3].name, "turn c03|c04 -> c02|c03");
  EXPECT_EQ(m.tasks[3].from_task, 2u);
  EXPECT_EQ(m.tasks[3].to_task, 4u);
  EXPECT_FALSE(m.tasks[2].forward);  // south
  EXPECT_EQ(m.tasks[5].type, om::TaskType::kGoTo);
  EXPECT_NEAR(m.tasks[5].goal.yaw, -M_PI / 2, 1e-9);
  // Segments: wanted only in [0, 35] m from the entry end of the rows.
  const auto& seg = m.tasks[4];
  EXPECT_TRUE(m.toolWanted(seg, defaultMap(), 10.0));
  EXPECT_FALSE(m.toolWanted(seg, defaultMap(), 50.0));
  EXPECT_TRUE(m.toolWanted(m.tasks[0], defaultMap(), 69.0));
  EXPECT_FALSE(m.toolWanted(m.tasks[0], defaultMap(), -1.0));  // lead-in: never
  EXPECT_FALSE(m.toolWanted(m.tasks[1], defaultMap(), 1.0));   // turn: never
}

TEST(DefaultMission, CoversEveryLaneOnceWithRowSkippingTurns) {
  const auto& map = defaultMap();
  const om::TractorSpec tractor;  // R = 4.5 m
  const auto m = om::defaultMission(map, tractor);
  std::multiset<std::size_t> lanes;
  std::vector<const om::Task*> order;
  for (std::size_t i = 0; i < m.tasks.size(); ++i) {
    const auto& t = m.tasks[i];
    // Lanes and turns alternate, starting and ending with a lane.
    EXPECT_EQ(t.type, i % 2 == 0 ? om::TaskType::kLane : om::TaskType::kTurn) << i;
    if (t.type == om::TaskType::kLane) {
      lanes.insert(t.lane);
      order.push_back(&t);
      EXPECT_EQ(t.tool_mode, om::Task::ToolMode::kAuto);
    }
  }
  ASSERT_EQ(map.lanes().size(), 15u);  // 5 dense + 1 + 5 sparse + 1 + 3 cherry
  ASSERT_EQ(lanes.size(), map.lanes().size());
  for (std::size_t l = 0; l < map.lanes().size(); ++l) EXPECT_EQ(lanes.count(l), 1u) << l;
  // Starts at the south end of the westernmost lane.
  EXPECT_EQ(map.lanes()[order.front()->lane].id, "d01|d02");
  EXPECT_TRUE(order.front()->forward);
  // Serpentine: consecutive lanes in opposite directions (entered from the headland the
  // previous one left into).
  int skips = 0, close = 0;
  for (std::size_t k = 1; k < order.size(); ++k) {
    EXPECT_NE(order[k]->forward, order[k - 1]->forward) << k;
    const double dx =
        std::abs(lateralX(map.lanes()[order[k]->lane]) - lateralX(map.lanes()[order[k - 1]->lane]));
    // A U-turn needs the lanes >= 2R = 9 m apart: rows are skipped (4.5-5 m lanes).
    if (dx >= 2.0 * tractor.min_turning_radius - 1e-6) {
      ++skips;
    } else {
      ++close;
    }
  }
  // Every turn skips rows, even in the cherry block: lane s06|c01 (8 m wide, same extent)
  // joins its three 5 m lanes, which makes 65.5, 75.5, 59, 70.5 possible.
  EXPECT_EQ(close, 0);
  EXPECT_EQ(skips, static_cast<int>(order.size()) - 1);
  // Dense block: the classic skip-one pattern 0, 2, 4, 1, 3.
  std::vector<std::string> ids;
  for (std::size_t k = 0; k < 5; ++k) ids.push_back(map.lanes()[order[k]->lane].id);
  EXPECT_EQ(ids, (std::vector<std::string>{"d01|d02", "d03|d04", "d05|d06", "d02|d03", "d04|d05"}));
}

TEST(DefaultMission, SmallerRadiusNeedsNoSkipping) {
  // With R = 2 m (2R = 4 m < 4.5 m lanes) the order is plain adjacent serpentine in a block.
  om::TractorSpec t;
  t.min_turning_radius = 2.0;
  const auto order = om::coverageOrder(defaultMap(), t.min_turning_radius);
  ASSERT_GE(order.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(order[k].lane, k);
}

// next_task: three cherry lanes (x = 65.5 north, 70.5 south, 75.5 north, 70 m of rows);
// the tractor is blocked on the turn into the second one.
TEST(DeferLane, TheBlockedLaneComesLastEachLaneFromWhereTheTractorIs) {
  const om::Mission m = om::loadMissionString(R"(tractor: {trailer: true}
tasks:
  - {lane: c01|c02, direction: north}
  - {turn: headland}
  - {lane: c02|c03, direction: south, spray: [[10, 30]]}
  - {turn: headland}
  - {lane: c03|c04, direction: north}
)",
                                              "three.yaml", defaultMap());
  ASSERT_EQ(m.tasks.size(), 5u);
  om::TaskProgress at;
  at.task_index = 1;  // on the turn c01|c02 -> c02|c03, in the north headland
  std::string why;
  const auto d = om::deferLane(m, defaultMap(), at, {68.0, 79.0, 0.0}, &why);
  ASSERT_TRUE(d.has_value()) << why;
  EXPECT_NE(why.find("lane c02|c03 deferred"), std::string::npos) << why;
  // go-to from the pose, lane c03|c04 from the north (where the tractor is), the turn in the
  // south headland, lane c02|c03 from the south: the other end of the blocked entrance
  ASSERT_EQ(d->tasks.size(), 4u);
  EXPECT_EQ(d->tasks[0].type, om::TaskType::kGoTo);
  EXPECT_TRUE(d->tasks[0].goal_has_heading);
  EXPECT_DOUBLE_EQ(d->tasks[0].goal.y, 79.0);
  EXPECT_EQ(d->tasks[1].name, "lane c03|c04");
  EXPECT_FALSE(d->tasks[1].forward) << "entered from the north, where the tractor is";
  EXPECT_EQ(d->tasks[2].type, om::TaskType::kTurn);
  EXPECT_EQ(d->tasks[2].from_task, 1u);
  EXPECT_EQ(d->tasks[2].to_task, 3u);
  EXPECT_EQ(d->tasks[3].name, "lane c02|c03");
  EXPECT_TRUE(d->tasks[3].forward) << "from the south: c03|c04 ends there";
  // its spray segment (10-30 m from the north entry) mirrored: 40-60 m from the south
  ASSERT_EQ(d->tasks[3].segments.size(), 1u);
  EXPECT_NEAR(d->tasks[3].segments[0].from, 40.0, 1e-9);
  EXPECT_NEAR(d->tasks[3].segments[0].to, 60.0, 1e-9);
  // The tool is still wanted on the same stretch of the rows.
  EXPECT_TRUE(d->toolWanted(d->tasks[3], defaultMap(), 50.0));
  EXPECT_FALSE(d->toolWanted(d->tasks[3], defaultMap(), 20.0));
}

TEST(DeferLane, NothingToDeferBetweenTheRowsOrAtTheLastLane) {
  const om::Mission m = om::loadMissionString(R"(tasks:
  - {lane: c01|c02, direction: north}
  - {turn: headland}
  - {lane: c02|c03, direction: south}
)",
                                              "two.yaml", defaultMap());
  std::string why;
  om::TaskProgress in_rows;
  in_rows.task_index = 0;
  in_rows.along_rows = 12.0;
  EXPECT_FALSE(om::deferLane(m, defaultMap(), in_rows, {65.5, 12.0, M_PI / 2}, &why));
  EXPECT_NE(why.find("between the rows of lane c01|c02"), std::string::npos) << why;
  om::TaskProgress before_rows = in_rows;
  before_rows.along_rows = -2.0;  // in its lead-in: the first lane goes last
  const auto d = om::deferLane(m, defaultMap(), before_rows, {65.5, -2.0, M_PI / 2}, &why);
  ASSERT_TRUE(d.has_value()) << why;
  ASSERT_EQ(d->tasks.size(), 4u);
  EXPECT_EQ(d->tasks[1].name, "lane c02|c03");
  EXPECT_TRUE(d->tasks[1].forward) << "from the south end, where the tractor stands";
  EXPECT_EQ(d->tasks[3].name, "lane c01|c02");
  EXPECT_FALSE(d->tasks[3].forward);
  om::TaskProgress turn;
  turn.task_index = 1;  // turning into the last lane: nothing to take first
  EXPECT_FALSE(om::deferLane(m, defaultMap(), turn, {68.0, 79.0, 0.0}, &why));
  EXPECT_NE(why.find("last task"), std::string::npos) << why;
}
