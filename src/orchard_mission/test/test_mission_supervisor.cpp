// Mission supervisor: headland avoid, dense-trees halt (SPEC.md results: an obstacle 5 m
// ahead in dense trees -> the planner's avoidance path is refused, halt while in view),
// release after the obstacle is gone for clear_time, lost -> stop, MissionState fields.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "orchard_map/geofence.hpp"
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
      om::MissionAutomaton::loadFile(std::string(ORCHARD_CONFIG_DIR) + "/mission_automaton.yaml"),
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
  // Entering dense trees on an avoidance route that rejoins the path there: no manoeuvre
  // (mode running, not avoiding), the planned route driven back at the treatment speed while
  // nothing is in the way; an obstacle on it: halt (waiting there would otherwise never end).
  i = in(2.0, Label::kDenseTrees, om::TaskType::kLane);
  i.on_avoidance_path = true;
  out = sup.step(i);
  EXPECT_EQ(out.command, om::Command::kContinue);
  EXPECT_EQ(out.state.mode, "running");
  EXPECT_EQ(out.state.path_status, "avoidance");
  EXPECT_EQ(out.state.max_speed, om::TractorSpec{}.treatment_speed);
  EXPECT_EQ(std::count(out.state.allowed_services.begin(), out.state.allowed_services.end(),
                       std::string("avoid")),
            0);
  i.stamp = 2.1;
  i.obstacle = {true, 4.0, false};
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

namespace {

struct ClosedLoop {
  double path_length = 0.0, spray_m = 0.0, max_lat_rows = 0.0, max_dense_speed = 0.0,
         max_headland_speed = 0.0, time = 0.0;
  int collisions = 0, spray_outside = 0, stalls = 0;
  double beyond_plan_margin = 0.0;      ///< m of the footprint beyond the planner's 1.5 m at most
  double outside_watchdog_fence = 0.0;  ///< m of base_link beyond the watchdog's 3 m
  std::size_t tasks = 0, planned_tasks = 0;
  bool finished = false, reversed = false;
  std::string unplannable;
  om::Pose2 first_contact{std::nan(""), std::nan(""), 0.0};
  om::Pose2 worst_fence_pose{std::nan(""), std::nan(""), 0.0};
  double worst_fence_s = 0.0;
};

// The default mission of `map` planned inside the geofence (plan margin 1.5 m, as the
// nodelet), pure pursuit on a kinematic bicycle (steering rate 0.6 rad/s, acceleration
// 0.8 m/s^2 as orchard_sim's tractor), the supervisor with the map's label at the true pose,
// the tool gate, the stall monitor fed with the progress.
ClosedLoop runClosedLoop(const orchard_map::OrchardMap& map, const om::TractorSpec& tractor) {
  ClosedLoop r;
  auto mission = om::defaultMission(map, tractor);
  om::PlannerParams pp;
  pp.geofence_margin = 1.5;
  om::Planner planner(map, tractor, pp);
  om::PlannerParams no_fence = pp;  // contacts with trees, trunks and structures only
  no_fence.geofence_margin = -1.0;
  const om::Planner contacts(map, tractor, no_fence);
  const orchard_map::Geofence plan_fence(map, pp.geofence_margin), watchdog_fence(map, 3.0);
  const om::Footprint fp = om::Footprint::of(tractor);
  std::vector<double> starts;
  const om::Path path = planner.missionPath(mission, &starts, &r.unplannable);
  r.tasks = mission.tasks.size();
  r.planned_tasks = starts.size();
  mission.tasks.resize(starts.size());
  r.path_length = path.length();
  r.reversed = path.hasReverse();
  if (starts.empty()) return r;
  const om::MissionProgress progress(mission, map, starts, path.length());
  om::PathTracker tracker(tractor);
  tracker.setPath(path);
  auto sup = makeSupervisor();
  const om::ToolGate gate(map);

  om::Pose2 pose = path.points.front().pose();
  double v = 0.0, steer = 0.0, max_speed = 0.0;
  const double dt = 0.01;
  om::DriveCommandData drive;
  bool spraying = false;
  for (int k = 0; k < 300000 && !r.finished; ++k) {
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
      i.progress = tracker.progress();
      const auto out = sup.step(i);
      r.stalls = out.stall.count;
      max_speed = out.state.max_speed;
      drive = om::driveCommand(out, track, tractor);
      r.finished = track.finished;
      r.time = t;
      om::ToolGateInput g;
      g.now = g.rules_stamp = g.pose_stamp = g.localisation_stamp = g.semantic_stamp = t;
      g.rules_allow = out.tools_allowed;
      g.mission_wants = prog.tool_wanted;
      g.pose = pose;
      g.localisation_lost = false;
      g.semantic_state = label;
      g.semantic_consistent = true;
      spraying = gate.evaluate(g).on;
      if (spraying && !map.toolAllowedAt(pose.p(), "sprayer")) ++r.spray_outside;
      const auto& task = mission.tasks[prog.task_index];
      // Lateral error in the rows, from 10 m past the row ends the lane was entered at (the
      // turn's arc ends 4 m + 4 m lead-in before the rows).
      if (task.type == om::TaskType::kLane && prog.along_rows > 10.0 &&
          prog.along_rows < map.lanes()[task.lane].length()) {
        r.max_lat_rows = std::max(r.max_lat_rows, std::abs(track.lateral_error));
      }
      if (label == Label::kDenseTrees) r.max_dense_speed = std::max(r.max_dense_speed, drive.speed);
      if (label == Label::kHeadland)
        r.max_headland_speed = std::max(r.max_headland_speed, drive.speed);
    }
    if (k % 10 == 0) {
      if (contacts.collidesWithMap(pose) && r.collisions++ == 0) r.first_contact = pose;
      for (const auto& c : fp.corners(pose)) {
        if (plan_fence.outside(c) > r.beyond_plan_margin) {
          r.beyond_plan_margin = plan_fence.outside(c);
          r.worst_fence_pose = pose;
          r.worst_fence_s = tracker.progress();
        }
      }
      r.outside_watchdog_fence =
          std::max(r.outside_watchdog_fence, watchdog_fence.outside(pose.p()));
    }
    v += std::clamp(drive.speed - v, -0.8 * dt, 0.8 * dt);
    steer += std::clamp(drive.steering_angle - steer, -0.6 * dt, 0.6 * dt);
    const double kap = std::tan(steer) / tractor.wheelbase, dist = v * dt;
    if (spraying) r.spray_m += std::abs(dist);
    if (std::abs(kap) < 1e-12) {
      pose.x += dist * std::cos(pose.yaw);
      pose.y += dist * std::sin(pose.yaw);
    } else {
      pose.x += (std::sin(pose.yaw + kap * dist) - std::sin(pose.yaw)) / kap;
      pose.y += (std::cos(pose.yaw) - std::cos(pose.yaw + kap * dist)) / kap;
      pose.yaw += kap * dist;
    }
  }
  return r;
}

}  // namespace

// Closed loop on the default map. SPEC.md result 1: the passage follows the mapped preferred
// paths and the behaviour changes with the semantic state.
TEST(MissionSupervisor, ClosedLoopDefaultMission) {
  const auto map = orchard_map::OrchardMap::loadFile(std::string(ORCHARD_REPO_DIR) +
                                                     "/maps/default_orchard.yaml");
  om::TractorSpec tractor;
  tractor.trailer = true;
  const ClosedLoop r = runClosedLoop(map, tractor);
  std::printf(
      "[ figures  ] closed loop: path %.0f m, finished %d, max |lateral| in rows %.3f m, "
      "sprayed %.1f m, max speed dense %.2f / headland %.2f m/s\n",
      r.path_length, r.finished ? 1 : 0, r.max_lat_rows, r.spray_m, r.max_dense_speed,
      r.max_headland_speed);
  EXPECT_EQ(r.planned_tasks, r.tasks);
  EXPECT_TRUE(r.finished);
  EXPECT_EQ(r.stalls, 0) << "a stall on a free orchard";
  EXPECT_EQ(r.collisions, 0);
  EXPECT_LT(r.max_lat_rows, 0.05);
  EXPECT_EQ(r.spray_outside, 0);
  // The three cherry lanes (rows 0..70 m, area -1.5..71.5 m): 3 x 70 m sprayed; the last
  // 10 cm of each are lost to the 10 Hz gate updates.
  EXPECT_GT(r.spray_m, 3 * 70.0 - 1.0);
  EXPECT_LT(r.spray_m, 3 * 70.0 + 1.0);
  EXPECT_LE(r.max_dense_speed, tractor.treatment_speed + 1e-9);
  EXPECT_GT(r.max_headland_speed, tractor.treatment_speed + 0.5);
}

// One generated layout (make_orchard.py --seed 701) with its rows at 0, 35 and 60 deg to the
// grid: the whole default mission fits (every turn planned inside the geofence), is driven to
// the end without a stall or a contact with a mapped tree, the lanes tracked as on the
// default orchard (5 cm), with and without a trailer (without one, turns may reverse).
TEST(MissionSupervisor, ClosedLoopAtAnyRowAngle) {
  for (const char* angle : {"0", "35", "60"}) {
    const auto map = orchard_map::OrchardMap::loadFile(
        std::string(ORCHARD_REPO_DIR) + "/src/orchard_mission/test/maps/angle_" + angle + ".yaml");
    for (bool trailer : {true, false}) {
      om::TractorSpec tractor;
      tractor.trailer = trailer;
      const ClosedLoop r = runClosedLoop(map, tractor);
      std::printf(
          "[ figures  ] rows at %s deg, trailer %d: %zu of %zu tasks planned, %.0f m%s, "
          "finished %d in %.0f s, max |lateral| in rows %.3f m, stalls %d, contacts %d, "
          "beyond the plan margin %.2f m\n",
          angle, trailer ? 1 : 0, r.planned_tasks, r.tasks, r.path_length,
          r.reversed ? " (reversing)" : "", r.finished ? 1 : 0, r.time, r.max_lat_rows, r.stalls,
          r.collisions, r.beyond_plan_margin);
      if (r.beyond_plan_margin > 0.0)
        std::printf("[ figures  ]   worst at (%.1f, %.1f, %.0f deg), s = %.1f m\n",
                    r.worst_fence_pose.x, r.worst_fence_pose.y,
                    r.worst_fence_pose.yaw * 180.0 / M_PI, r.worst_fence_s);
      EXPECT_EQ(r.planned_tasks, r.tasks) << angle << " deg: " << r.unplannable;
      EXPECT_TRUE(r.finished) << angle << " deg, trailer " << trailer;
      EXPECT_EQ(r.stalls, 0) << angle << " deg, trailer " << trailer;
      EXPECT_EQ(r.collisions, 0) << angle << " deg, trailer " << trailer << ": first at ("
                                 << r.first_contact.x << ", " << r.first_contact.y << ")";
      EXPECT_LT(r.max_lat_rows, 0.05) << angle << " deg, trailer " << trailer;
      EXPECT_EQ(r.spray_outside, 0) << angle << " deg, trailer " << trailer;
      EXPECT_EQ(r.outside_watchdog_fence, 0.0) << angle << " deg, trailer " << trailer;
      // forward first: no reversing where a forward turn fits (all do on these layouts), and
      // the footprint within the planner's margin (it tracks its plan)
      EXPECT_FALSE(r.reversed) << angle << " deg, trailer " << trailer;
      EXPECT_LT(r.beyond_plan_margin, 0.25) << angle << " deg, trailer " << trailer;
    }
  }
}

TEST(MissionSupervisor, SpeedCapLimitsEveryRule) {
  om::SupervisorParams p;
  p.speed_cap = 1.7;
  om::MissionSupervisor sup(
      om::Rules::loadFile(std::string(ORCHARD_CONFIG_DIR) + "/mission_rules.yaml"),
      om::MissionAutomaton::loadFile(std::string(ORCHARD_CONFIG_DIR) + "/mission_automaton.yaml"),
      om::TractorSpec{}, p);
  auto out = sup.step(in(0.0, Label::kHeadland, om::TaskType::kTurn));  // rules: 2.5 m/s
  EXPECT_DOUBLE_EQ(out.state.max_speed, 1.7);
  EXPECT_DOUBLE_EQ(out.speed_limit, 1.7);
  out = sup.step(in(0.1, Label::kDenseTrees, om::TaskType::kLane));  // treatment 1.5 < cap
  EXPECT_DOUBLE_EQ(out.state.max_speed, 1.5);
}
