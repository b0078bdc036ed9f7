// Mission supervisor (SPEC.md section 5): combines mission progress, the rule tables, the
// localisation and semantic supervisors and the obstacle status into the MissionState
// fields and a command for the drive control: continue / avoid / halt / stop. ROS-free; time
// only from the input stamps.
//
// The automaton is data (MissionAutomaton, config/mission_automaton.yaml); the modes of the
// shipped file: running, avoiding, halted (obstacle on the path, or a moving obstacle about to
// cross it: wait until it has been gone for clear_time), waiting (a stall waited out at idle),
// stalled (a stall the rules' alternatives did not resolve: stop, ask the operator), stopped
// (localisation lost or an unknown mode), paused, finished. Stalls: StallMonitor.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "orchard_mission/mission.hpp"
#include "orchard_mission/mission_automaton.hpp"
#include "orchard_mission/rules.hpp"
#include "orchard_mission/stall.hpp"

namespace orchard_mission {

struct ObstacleStatus {
  bool on_path = false;  ///< an obstacle on the path being followed within the look-ahead
  double distance = std::numeric_limits<double>::infinity();  ///< along the path, m
  bool avoidance_found = false;  ///< the planner found an avoidance path (Planner::avoid)
  /// A moving obstacle's predicted track meets the footprint if the tractor drives on
  /// (MovingObstacles::decide): yield, whatever the semantic state (never avoid a mover).
  bool moving_conflict = false;
  std::string where;  ///< e.g. "at (63.1, 40.2)", appended to the blocking reason
  /// m/s to pass what stands beside the path (passing.hpp, assessPassing); infinity: no cap
  double pass_speed = std::numeric_limits<double>::infinity();
  std::string pass_what;  ///< e.g. "0.45 m beside the footprint at (63.1, 40.2)"
};

struct SupervisorInput {
  double stamp = 0.0;  ///< s
  std::size_t task_index = 0;
  std::string task_name;
  TaskType task_type = TaskType::kLane;
  bool paused = false;                  ///< operator pause
  bool finished = false;                ///< the mission's last task is done
  Label map_state = Label::kOpenField;  ///< the a-priori map at the estimated pose
  Label detected_state = Label::kOpenField;
  bool semantic_consistent = true;  ///< as the semantic supervisor reports it
  std::string localisation_mode = "full";
  ObstacleStatus obstacle;
  bool on_avoidance_path = false;  ///< currently following an avoidance path
  double progress = 0.0;           ///< m along the mission path (the stall monitor's measure)
  /// a latched stop outside this supervisor waits for an operator (the fence guard): reported
  /// as such, not counted as a stall
  bool operator_stop = false;
};

/// The fields of orchard_msgs/MissionState (strings as its constants).
struct MissionStateData {
  std::string task;
  std::uint32_t task_index = 0;
  std::uint8_t semantic_state = 1;
  std::string mode;
  std::vector<std::string> allowed_services;  ///< drive, spray, avoid
  double max_speed = 0.0;
  std::string obstacle_behaviour = "halt";  ///< none | avoid | halt
  std::string path_status = "none";         ///< direct | avoidance | none
};

struct SupervisorOutput {
  MissionStateData state;
  Command command = Command::kStop;
  bool reduced_rpm = false;
  bool tools_allowed = false;  ///< rules allow the tool (input to the ToolGate)
  TaskState task_state = TaskState::kDrivingLane;
  Action action;
  /// m/s the state allows when moving: the rules' max_speed under SupervisorParams::speed_cap
  /// (state.max_speed is this while moving, 0 while halted or stopped)
  double speed_limit = 0.0;
  /// what keeps the tractor from progressing now ("" while it progresses)
  std::string blocking;
  /// why the speed is below the rules' while moving ("" when it is not): passing slowly
  std::string slowed;
  StallStatus stall;  ///< the stall monitor's status (stalled = false without `stall:` rules)
  /// the stall's current alternative is a fresh plan: plan round what blocks now
  bool replan_requested = false;
  /// the stall's current alternative is next_task: defer the lane ahead (deferLane), then
  /// restart() on the new mission path, or skipAlternative() when nothing can be deferred
  bool defer_requested = false;
};

struct SupervisorParams {
  double clear_time = 1.0;  ///< s an obstacle must be gone before a halt is released
  /// m/s, caps every rule's max_speed: the speed at which the tractor stops within what its
  /// sensors see (sensingSpeedLimit); infinity = no cap
  double speed_cap = std::numeric_limits<double>::infinity();
};

/// The fields of orchard_msgs/DriveCommand.
struct DriveCommandData {
  double speed = 0.0;           ///< m/s, >= 0 with a trailer
  double steering_angle = 0.0;  ///< rad, + = left
  bool reduced_engine_rpm = false;
};

struct TrackerOutput;

/// The final rule set for the next 0.5-1 m: halt/stop -> speed 0 (steering held at the
/// tracker's value), reduced rpm as the supervisor says; continue/avoid -> the tracker's
/// command with its speed clamped to the state's max_speed (and never backwards with a
/// trailer).
DriveCommandData driveCommand(const SupervisorOutput& sup, const TrackerOutput& track,
                              const TractorSpec& tractor);

class MissionSupervisor {
 public:
  MissionSupervisor(Rules rules, MissionAutomaton automaton, TractorSpec tractor,
                    SupervisorParams params = {});
  SupervisorOutput step(const SupervisorInput& in);
  /// The operator resolved a stall (/mission/resume): count from now.
  void resume(double stamp);
  /// The stall's current alternative cannot act here: try the next one now.
  void skipAlternative(double stamp);
  /// The mission path was replaced (next_task): the stall is resolved, progress counts from
  /// `progress` on the new path.
  void restart(double stamp, double progress);
  const std::string& mode() const { return mode_; }
  const Rules& rules() const { return rules_; }
  static TaskState taskState(const SupervisorInput& in);

 private:
  Rules rules_;
  MissionAutomaton automaton_;
  TractorSpec tractor_;
  SupervisorParams params_;
  std::optional<StallMonitor> stall_;
  std::string mode_;
  double last_obstacle_stamp_ = -std::numeric_limits<double>::infinity();
};

}  // namespace orchard_mission
