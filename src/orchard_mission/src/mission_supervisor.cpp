// Mission supervisor automaton.
#include "orchard_mission/mission_supervisor.hpp"

#include <algorithm>
#include <iomanip>
#include <sstream>
#include <utility>

#include "orchard_mission/tracker.hpp"

namespace orchard_mission {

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

MissionSupervisor::MissionSupervisor(Rules rules, MissionAutomaton automaton, TractorSpec tractor,
                                     SupervisorParams params)
    : rules_(std::move(rules)),
      automaton_(std::move(automaton)),
      tractor_(tractor),
      params_(params),
      mode_(automaton_.initialMode()) {
  if (rules_.stall()) stall_.emplace(*rules_.stall());
}

void MissionSupervisor::resume(double stamp) {
  if (stall_) stall_->resume(stamp);
}

void MissionSupervisor::skipAlternative(double stamp) {
  if (stall_) stall_->skip(stamp);
}

void MissionSupervisor::restart(double stamp, double progress) {
  if (stall_) stall_->restart(stamp, progress);
}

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

  // What keeps the tractor from progressing, for the operator and the stall report.
  std::ostringstream why;
  why << std::fixed << std::setprecision(1);
  if (a.stop) {
    why << "stopped by the rules";
    for (const auto& r : a.reasons) why << ": " << r;
  } else if (in.obstacle.moving_conflict) {
    why << "a moving obstacle predicted to cross the path";
  } else if (in.obstacle.on_path) {
    why << "an obstacle on the path " << in.obstacle.distance << " m ahead";
    if (a.obstacle != ObstacleBehaviour::kAvoid)
      why << " (" << orchard_map::labelName(a.semantic) << ": halt until it is gone)";
    else if (!in.obstacle.avoidance_found)
      why << " (no avoidance path found)";
  }
  if (why.tellp() > 0 && !in.obstacle.where.empty() && !a.stop) why << " " << in.obstacle.where;
  out.blocking = why.str();

  if (stall_) {
    const bool active = out.task_state != TaskState::kFinished &&
                        out.task_state != TaskState::kPaused && !a.stop && !in.operator_stop;
    out.stall = stall_->update(in.stamp, in.progress, a.semantic, out.blocking, active);
  }
  const StallStatus& st = out.stall;
  const bool obstacle = in.obstacle.on_path || in.obstacle.moving_conflict;
  MissionConditions c;
  c[Condition::kFinished] = out.task_state == TaskState::kFinished;
  c[Condition::kStopRule] = a.stop;
  c[Condition::kPaused] = out.task_state == TaskState::kPaused;
  c[Condition::kOperatorNeeded] = st.stalled && st.action == StallAction::kAskOperator;
  c[Condition::kStallWait] =
      st.stalled && (st.action == StallAction::kWaitIdle || st.action == StallAction::kNextTask) &&
      (obstacle || obstacle_recent);
  c[Condition::kStallReplan] = st.stalled && st.action == StallAction::kReplan;
  c[Condition::kObstacle] = obstacle;
  c[Condition::kOnPath] = in.obstacle.on_path;
  c[Condition::kMover] = in.obstacle.moving_conflict;
  c[Condition::kObstacleRecent] = obstacle_recent;
  c[Condition::kAvoidAllowed] = a.obstacle == ObstacleBehaviour::kAvoid;
  c[Condition::kAvoidanceFound] = in.obstacle.avoidance_found;
  c[Condition::kOnAvoidancePath] = in.on_avoidance_path;
  const Transition& tr = automaton_.step(mode_, c);
  mode_ = tr.mode;
  out.command = tr.command;
  const std::string& path = tr.path;
  out.replan_requested = c[Condition::kStallReplan];
  out.defer_requested = st.stalled && st.action == StallAction::kNextTask;
  if (out.blocking.empty() && !tr.moves() && !c[Condition::kFinished])
    out.blocking = c[Condition::kPaused] ? "paused by the operator" : "halted (" + tr.mode + ")";
  if (st.stalled) out.blocking = st.reason;

  const bool moving = out.command == Command::kContinue || out.command == Command::kAvoid;
  out.reduced_rpm = (!moving && a.reduced_rpm) || tr.idle;
  out.tools_allowed = a.tools_allowed && moving;
  MissionStateData& s = out.state;
  s.task = in.task_name;
  s.task_index = static_cast<std::uint32_t>(in.task_index);
  s.semantic_state = static_cast<std::uint8_t>(a.semantic);
  s.mode = mode_;
  out.speed_limit = std::min(a.max_speed, params_.speed_cap);
  if (in.obstacle.pass_speed < out.speed_limit) {
    out.speed_limit = in.obstacle.pass_speed;
    std::ostringstream o;
    o << std::fixed << std::setprecision(2) << "passing an obstacle slowly (" << out.speed_limit
      << " m/s): " << in.obstacle.pass_what;
    if (moving) out.slowed = o.str();
  }
  s.max_speed = moving ? out.speed_limit : 0.0;
  s.obstacle_behaviour = obstacleBehaviourName(a.obstacle);
  s.path_status = path;
  if (moving && s.max_speed > 0.0) s.allowed_services.push_back("drive");
  if (out.tools_allowed) s.allowed_services.push_back("spray");
  if (a.obstacle == ObstacleBehaviour::kAvoid) s.allowed_services.push_back("avoid");
  return out;
}

}  // namespace orchard_mission
