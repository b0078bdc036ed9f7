// Mission supervisor automaton.
#include "orchard_mission/mission_supervisor.hpp"

#include <algorithm>
#include <utility>

#include "orchard_mission/tracker.hpp"

namespace orchard_mission {

const char* commandName(Command c) {
  switch (c) {
    case Command::kContinue:
      return "continue";
    case Command::kAvoid:
      return "avoid";
    case Command::kHalt:
      return "halt";
    case Command::kStop:
      return "stop";
  }
  return "?";
}

DriveCommandData driveCommand(const SupervisorOutput& sup, const TrackerOutput& track,
                              const TractorSpec& tractor) {
  DriveCommandData d;
  d.steering_angle = track.steering_angle;
  d.reduced_engine_rpm = sup.reduced_rpm;
  const bool moving = sup.command == Command::kContinue || sup.command == Command::kAvoid;
  if (!moving || track.finished) return d;
  const double vmax = std::max(0.0, sup.state.max_speed);
  d.speed = std::clamp(track.speed, -vmax, vmax);
  if (tractor.trailer && d.speed < 0.0) d.speed = 0.0;
  return d;
}

MissionSupervisor::MissionSupervisor(Rules rules, TractorSpec tractor, SupervisorParams params)
    : rules_(std::move(rules)), tractor_(tractor), params_(params) {}

TaskState MissionSupervisor::taskState(const SupervisorInput& in) {
  if (in.finished) return TaskState::kFinished;
  if (in.paused) return TaskState::kPaused;
  switch (in.task_type) {
    case TaskType::kLane:
      return TaskState::kDrivingLane;
    case TaskType::kTurn:
      return TaskState::kTurning;
    case TaskType::kGoTo:
      return TaskState::kTransit;
  }
  return TaskState::kTransit;
}

SupervisorOutput MissionSupervisor::step(const SupervisorInput& in) {
  SupervisorOutput out;
  out.task_state = taskState(in);
  out.action =
      rules_.evaluate(out.task_state, in.map_state, in.detected_state, in.semantic_consistent,
                      in.localisation_mode, tractor_.treatment_speed, tractor_.max_speed);
  const Action& a = out.action;
  if (in.obstacle.on_path || in.obstacle.moving_conflict) last_obstacle_stamp_ = in.stamp;
  const bool obstacle_recent = in.stamp - last_obstacle_stamp_ < params_.clear_time;

  std::string path = "direct";
  if (out.task_state == TaskState::kFinished) {
    mode_ = "finished";
    out.command = Command::kStop;
    path = "none";
  } else if (a.stop) {
    mode_ = "stopped";
    out.command = Command::kStop;
    path = "none";
  } else if (out.task_state == TaskState::kPaused) {
    mode_ = "paused";
    out.command = Command::kHalt;
    path = "none";
  } else if (in.obstacle.on_path || in.obstacle.moving_conflict ||
             (mode_ == "halted" && obstacle_recent)) {
    // Obstacle on the path followed, a mover about to cross it (or a halt not yet released).
    if (a.obstacle == ObstacleBehaviour::kAvoid && in.obstacle.on_path &&
        !in.obstacle.moving_conflict && in.obstacle.avoidance_found) {
      mode_ = "avoiding";
      out.command = Command::kAvoid;
      path = "avoidance";
    } else {
      // halt (dense trees: never avoid), or avoid without a path, or `none`: stop safely.
      mode_ = "halted";
      out.command = Command::kHalt;
      path = "none";
    }
  } else if (in.on_avoidance_path && a.obstacle == ObstacleBehaviour::kAvoid) {
    mode_ = "avoiding";
    out.command = Command::kContinue;
    path = "avoidance";
  } else if (in.on_avoidance_path) {
    // Avoidance no longer allowed here (e.g. drove into trees, mode degraded): halt.
    mode_ = "halted";
    out.command = Command::kHalt;
    path = "none";
  } else {
    mode_ = "running";
    out.command = Command::kContinue;
  }

  const bool moving = out.command == Command::kContinue || out.command == Command::kAvoid;
  out.reduced_rpm = !moving && a.reduced_rpm;
  out.tools_allowed = a.tools_allowed && moving;
  MissionStateData& s = out.state;
  s.task = in.task_name;
  s.task_index = static_cast<std::uint32_t>(in.task_index);
  s.semantic_state = static_cast<std::uint8_t>(a.semantic);
  s.mode = mode_;
  out.speed_limit = std::min(a.max_speed, params_.speed_cap);
  s.max_speed = moving ? out.speed_limit : 0.0;
  s.obstacle_behaviour = obstacleBehaviourName(a.obstacle);
  s.path_status = path;
  if (moving && s.max_speed > 0.0) s.allowed_services.push_back("drive");
  if (out.tools_allowed) s.allowed_services.push_back("spray");
  if (a.obstacle == ObstacleBehaviour::kAvoid) s.allowed_services.push_back("avoid");
  return out;
}

}  // namespace orchard_mission
