// Mission supervisor: headland avoid, dense-trees halt (SPEC.md results: an obstacle 5 m
// ahead in dense trees -> the planner's avoidance path is refused, halt while in view),
// release after the obstacle is gone for clear_time, lost -> stop, MissionState fields.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "orchard_mission/mission_supervisor.hpp"
#include "orchard_mission/planner.hpp"
#include "orchard_mission/tool_gate.hpp"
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

TEST(MissionSupervisor, YieldsToAMovingObstacleEvenWhereAvoidanceIsAllowed) {
  // Headland: a static obstacle would be avoided; a person about to cross is waited for (an
  // avoidance path around a walker is void by the time it is driven), released clear_time
  // (1 s) after the predicted conflict is gone, at the headland speed again.
  auto sup = makeSupervisor();
  auto i = in(0.0, Label::kHeadland, om::TaskType::kTurn);
  const double headland_speed = sup.step(i).state.max_speed;
  i.stamp = 0.1;
  i.obstacle = {true, 6.0, true};
  i.obstacle.moving_conflict = true;
  auto out = sup.step(i);
  EXPECT_EQ(out.command, om::Command::kHalt);
  EXPECT_EQ(out.state.mode, "halted");
  EXPECT_EQ(out.state.max_speed, 0.0);
  EXPECT_FALSE(out.tools_allowed);
  i.obstacle = {};
  i.obstacle.moving_conflict = true;  // not on the path yet, but it will be
  i.stamp = 0.5;
  EXPECT_EQ(sup.step(i).command, om::Command::kHalt);
  i.obstacle = {};
  i.stamp = 1.2;  // 0.7 s after the last conflict: still waiting
  EXPECT_EQ(sup.step(i).command, om::Command::kHalt);
  i.stamp = 1.6;
  out = sup.step(i);
  EXPECT_EQ(out.command, om::Command::kContinue);
  EXPECT_EQ(out.state.mode, "running");
  EXPECT_EQ(out.state.max_speed, headland_speed);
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
  // Dense detected as sparse: a pair the semantic supervisor's table tolerates, so it declares
  // consistency and spraying is allowed; while it still declares the inconsistency (its
  // recovery hold) the mission keeps the tools off.
  i.detected_state = Label::kSparseTrees;
  EXPECT_FALSE(sup.step(i).tools_allowed);
  i.semantic_consistent = true;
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

// Closed loop on the default map: default mission path (planner), pure pursuit on a kinematic
// bicycle (steering rate 0.6 rad/s, acceleration 0.8 m/s^2 as orchard_sim's tractor), the
// supervisor with the map's label at the true pose, the tool gate. SPEC.md result 1: the
// passage follows the mapped preferred paths and the behaviour changes with the semantic state.
TEST(MissionSupervisor, ClosedLoopDefaultMission) {
  const auto map = orchard_map::OrchardMap::loadFile(std::string(ORCHARD_REPO_DIR) +
                                                     "/maps/default_orchard.yaml");
  om::TractorSpec tractor;
  tractor.trailer = true;
  const auto mission = om::defaultMission(map, tractor);
  om::Planner planner(map, tractor);
  std::vector<double> starts;
  const om::Path path = planner.missionPath(mission, &starts);
  const om::MissionProgress progress(mission, map, starts, path.length());
  om::PathTracker tracker(tractor);
  tracker.setPath(path);
  auto sup = makeSupervisor();
  const om::ToolGate gate(map);

  om::Pose2 pose = path.points.front().pose();
  double v = 0.0, steer = 0.0, max_speed = 0.0;
  double spray_m = 0.0, max_lat_rows = 0.0, max_dense_speed = 0.0, max_headland_speed = 0.0;
  int collisions = 0, spray_outside = 0;
  bool finished = false;
  const double dt = 0.01;
  om::DriveCommandData drive;
  bool spraying = false;
  for (int k = 0; k < 300000 && !finished; ++k) {
    const double t = k * dt;
    if (k % 10 == 0) {
      const auto prog = progress.at(tracker.progress());
      const auto track = tracker.update(pose, v, max_speed);
      const Label label = map.labelAt(pose.p());
      om::SupervisorInput i;
      i.stamp = t;
      i.task_index = prog.task_index;
      i.task_name = mission.tasks[prog.task_index].name;
      i.task_type = mission.tasks[prog.task_index].type;
      i.finished = track.finished;
      i.map_state = i.detected_state = label;
      const auto out = sup.step(i);
      max_speed = out.state.max_speed;
      drive = om::driveCommand(out, track, tractor);
      finished = track.finished;
      om::ToolGateInput g;
      g.now = g.rules_stamp = g.pose_stamp = g.localisation_stamp = g.semantic_stamp = t;
      g.rules_allow = out.tools_allowed;
      g.mission_wants = prog.tool_wanted;
      g.pose = pose;
      g.localisation_lost = false;
      g.semantic_state = label;
      g.semantic_consistent = true;
      spraying = gate.evaluate(g).on;
      if (spraying && !map.toolAllowedAt(pose.p(), "sprayer")) ++spray_outside;
      const auto& task = mission.tasks[prog.task_index];
      // Lateral error in the rows, from 10 m past the row ends the lane was entered at (the
      // turn's arc ends 4 m + 4 m lead-in before the rows).
      if (task.type == om::TaskType::kLane && prog.along_rows > 10.0 &&
          prog.along_rows < map.lanes()[task.lane].length()) {
        max_lat_rows = std::max(max_lat_rows, std::abs(track.lateral_error));
      }
      if (label == Label::kDenseTrees) max_dense_speed = std::max(max_dense_speed, drive.speed);
      if (label == Label::kHeadland) max_headland_speed = std::max(max_headland_speed, drive.speed);
    }
    if (planner.collidesWithMap(pose)) ++collisions;
    v += std::clamp(drive.speed - v, -0.8 * dt, 0.8 * dt);
    steer += std::clamp(drive.steering_angle - steer, -0.6 * dt, 0.6 * dt);
    const double kap = std::tan(steer) / tractor.wheelbase, dist = v * dt;
    if (spraying) spray_m += dist;
    if (std::abs(kap) < 1e-12) {
      pose.x += dist * std::cos(pose.yaw);
      pose.y += dist * std::sin(pose.yaw);
    } else {
      pose.x += (std::sin(pose.yaw + kap * dist) - std::sin(pose.yaw)) / kap;
      pose.y += (std::cos(pose.yaw) - std::cos(pose.yaw + kap * dist)) / kap;
      pose.yaw += kap * dist;
    }
  }
  std::printf(
      "[ figures  ] closed loop: path %.0f m, finished %d, max |lateral| in rows %.3f m, "
      "sprayed %.1f m, max speed dense %.2f / headland %.2f m/s\n",
      path.length(), finished ? 1 : 0, max_lat_rows, spray_m, max_dense_speed, max_headland_speed);
  EXPECT_TRUE(finished);
  EXPECT_EQ(collisions, 0);
  EXPECT_LT(max_lat_rows, 0.05);
  EXPECT_EQ(spray_outside, 0);
  // The three cherry lanes (rows 0..70 m, area -1.5..71.5 m): 3 x 70 m sprayed; the last
  // 10 cm of each are lost to the 10 Hz gate updates.
  EXPECT_GT(spray_m, 3 * 70.0 - 1.0);
  EXPECT_LT(spray_m, 3 * 70.0 + 1.0);
  EXPECT_LE(max_dense_speed, tractor.treatment_speed + 1e-9);
  EXPECT_GT(max_headland_speed, tractor.treatment_speed + 0.5);
}

TEST(MissionSupervisor, SpeedCapLimitsEveryRule) {
  om::SupervisorParams p;
  p.speed_cap = 1.7;
  om::MissionSupervisor sup(
      om::Rules::loadFile(std::string(ORCHARD_CONFIG_DIR) + "/mission_rules.yaml"),
      om::TractorSpec{}, p);
  auto out = sup.step(in(0.0, Label::kHeadland, om::TaskType::kTurn));  // rules: 2.5 m/s
  EXPECT_DOUBLE_EQ(out.state.max_speed, 1.7);
  EXPECT_DOUBLE_EQ(out.speed_limit, 1.7);
  out = sup.step(in(0.1, Label::kDenseTrees, om::TaskType::kLane));  // treatment 1.5 < cap
  EXPECT_DOUBLE_EQ(out.state.max_speed, 1.5);
}
