// Mission supervisor: headland avoid, dense-trees halt (SPEC.md results: an obstacle 5 m
// ahead in dense trees -> the planner's avoidance path is refused, halt while in view),
// release after the obstacle is gone for clear_time, lost -> stop, MissionState fields.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "orchard_mission/mission_supervisor.hpp"
#include "orchard_mission/tracker.hpp"

namespace om = orchard_mission;
using orchard_map::Label;

namespace {

om::MissionSupervisor makeSupervisor() {
  return om::MissionSupervisor(
      om::Rules::loadFile(std::string(ORCHARD_CONFIG_DIR) + "/mission_rules.yaml"),
      om::TractorSpec{}, om::SupervisorParams{1.0});
}

om::SupervisorInput in(double t, Label l, om::TaskType type) {
  om::SupervisorInput i;
  i.stamp = t;
  i.task_index = 3;
  i.task_name = "lane d04|d05";
  i.task_type = type;
  i.map_state = l;
  i.detected_state = l;
  return i;
}

bool has(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

}  // namespace

TEST(MissionSupervisor, HeadlandObstacleIsAvoided) {
  auto sup = makeSupervisor();
  auto i = in(0.0, Label::kHeadland, om::TaskType::kTurn);
  auto out = sup.step(i);
  EXPECT_EQ(out.command, om::Command::kContinue);
  EXPECT_EQ(out.state.mode, "running");
  EXPECT_EQ(out.state.path_status, "direct");
  EXPECT_EQ(out.state.obstacle_behaviour, "avoid");
  EXPECT_TRUE(has(out.state.allowed_services, "avoid"));
  EXPECT_TRUE(has(out.state.allowed_services, "drive"));
  EXPECT_FALSE(has(out.state.allowed_services, "spray"));
  EXPECT_EQ(out.state.semantic_state, 2);
  EXPECT_EQ(out.state.task, "lane d04|d05");
  EXPECT_EQ(out.state.task_index, 3u);
  const double headland_speed = out.state.max_speed;
  i.stamp = 0.1;
  i.obstacle = {true, 6.0, true};
  out = sup.step(i);
  EXPECT_EQ(out.command, om::Command::kAvoid);
  EXPECT_EQ(out.state.mode, "avoiding");
  EXPECT_EQ(out.state.path_status, "avoidance");
  EXPECT_EQ(out.state.max_speed, headland_speed);
  EXPECT_FALSE(out.reduced_rpm);
  // Following the avoidance path, the obstacle no longer on it: keep avoiding.
  i.stamp = 0.2;
  i.obstacle = {};
  i.on_avoidance_path = true;
  out = sup.step(i);
  EXPECT_EQ(out.command, om::Command::kContinue);
  EXPECT_EQ(out.state.path_status, "avoidance");
  // Avoid allowed but no avoidance path: halt, no path.
  i.on_avoidance_path = false;
  i.stamp = 0.3;
  i.obstacle = {true, 6.0, false};
  out = sup.step(i);
  EXPECT_EQ(out.command, om::Command::kHalt);
  EXPECT_EQ(out.state.path_status, "none");
  EXPECT_EQ(out.state.max_speed, 0.0);
}

TEST(MissionSupervisor, DenseTreesHaltAtReducedRpmUntilTheObstacleIsGone) {
  auto sup = makeSupervisor();
  auto i = in(10.0, Label::kDenseTrees, om::TaskType::kLane);
  auto out = sup.step(i);
  EXPECT_EQ(out.command, om::Command::kContinue);
  EXPECT_LE(out.state.max_speed, om::TractorSpec{}.treatment_speed);
  EXPECT_TRUE(out.tools_allowed);
  EXPECT_TRUE(has(out.state.allowed_services, "spray"));
  EXPECT_FALSE(has(out.state.allowed_services, "avoid"));
  EXPECT_EQ(out.state.obstacle_behaviour, "halt");
  // Obstacle 5 m ahead; the planner found an avoidance path: refused.
  for (double t = 10.1; t < 15.0; t += 0.1) {
    i.stamp = t;
    i.obstacle = {true, 5.0, true};
    out = sup.step(i);
    EXPECT_EQ(out.command, om::Command::kHalt);
    EXPECT_EQ(out.state.mode, "halted");
    EXPECT_EQ(out.state.path_status, "none");
    EXPECT_TRUE(out.reduced_rpm);
    EXPECT_FALSE(out.tools_allowed);  // no spraying standing still
    EXPECT_EQ(out.state.max_speed, 0.0);
  }
  // Gone at t = 15.0: still halted for clear_time (1 s), then continue.
  i.obstacle = {};
  i.stamp = 15.0;
  EXPECT_EQ(sup.step(i).command, om::Command::kHalt);
  i.stamp = 15.8;
  EXPECT_EQ(sup.step(i).command, om::Command::kHalt);
  i.stamp = 16.0;
  out = sup.step(i);
  EXPECT_EQ(out.command, om::Command::kContinue);
  EXPECT_EQ(out.state.mode, "running");
  EXPECT_FALSE(out.reduced_rpm);
}

TEST(MissionSupervisor, DegradedModesAndInconsistency) {
  auto sup = makeSupervisor();
  auto i = in(0.0, Label::kHeadland, om::TaskType::kTurn);
  i.localisation_mode = "lost";
  auto out = sup.step(i);
  EXPECT_EQ(out.command, om::Command::kStop);
  EXPECT_EQ(out.state.mode, "stopped");
  EXPECT_EQ(out.state.max_speed, 0.0);
  EXPECT_TRUE(out.state.allowed_services.empty());
  // Map dense trees, sensors headland: no spraying (SPEC.md), still driving.
  i = in(1.0, Label::kDenseTrees, om::TaskType::kLane);
  i.detected_state = Label::kHeadland;
  i.semantic_consistent = false;
  out = sup.step(i);
  EXPECT_EQ(out.command, om::Command::kContinue);
  EXPECT_FALSE(out.tools_allowed);
  EXPECT_FALSE(has(out.state.allowed_services, "spray"));
  // Dense detected as sparse: spraying allowed.
  i.detected_state = Label::kSparseTrees;
  EXPECT_TRUE(sup.step(i).tools_allowed);
  // Finished.
  i.finished = true;
  out = sup.step(i);
  EXPECT_EQ(out.state.mode, "finished");
  EXPECT_EQ(out.command, om::Command::kStop);
  // Entering dense trees while on an avoidance path: halt (no manoeuvres there).
  i = in(2.0, Label::kDenseTrees, om::TaskType::kLane);
  i.on_avoidance_path = true;
  EXPECT_EQ(sup.step(i).command, om::Command::kHalt);
}

TEST(MissionSupervisor, DriveCommandFromSupervisorAndTracker) {
  auto sup = makeSupervisor();
  om::TractorSpec tractor;
  om::TrackerOutput track;
  track.speed = 2.8;
  track.steering_angle = 0.1;
  // Dense trees: clamped to the treatment speed.
  auto out = sup.step(in(0.0, Label::kDenseTrees, om::TaskType::kLane));
  auto d = om::driveCommand(out, track, tractor);
  EXPECT_DOUBLE_EQ(d.speed, tractor.treatment_speed);
  EXPECT_DOUBLE_EQ(d.steering_angle, 0.1);
  EXPECT_FALSE(d.reduced_engine_rpm);
  // Halted for an obstacle in dense trees: speed 0 at reduced rpm.
  auto i = in(0.1, Label::kDenseTrees, om::TaskType::kLane);
  i.obstacle = {true, 5.0, true};
  out = sup.step(i);
  d = om::driveCommand(out, track, tractor);
  EXPECT_EQ(d.speed, 0.0);
  EXPECT_TRUE(d.reduced_engine_rpm);
  // Reversing with a trailer: never.
  tractor.trailer = true;
  track.speed = -1.0;
  out = sup.step(in(5.0, Label::kHeadland, om::TaskType::kTurn));
  EXPECT_EQ(om::driveCommand(out, track, tractor).speed, 0.0);
  tractor.trailer = false;
  EXPECT_DOUBLE_EQ(om::driveCommand(out, track, tractor).speed, -1.0);
}
