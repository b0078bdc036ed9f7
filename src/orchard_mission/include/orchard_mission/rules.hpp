// The mission supervisor's action tables as data (SPEC.md section 5; config/mission_rules.yaml):
// semantic state x task state -> max speed, obstacle behaviour, tool engagement, reduced
// engine rpm; overlays for the localisation supervisor's modes (lost -> stop) and for an
// inconsistent semantic supervisor (map and sensors disagree -> no tools). Validated at
// load: every (semantic, task) combination covered exactly once, unknown names rejected.
// ROS-free.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "orchard_map/orchard_map.hpp"
#include "orchard_mission/passing.hpp"
#include "orchard_mission/self_start.hpp"
#include "orchard_mission/stall.hpp"

namespace orchard_common {
class DataNode;
}

namespace orchard_mission {

using orchard_map::Label;

enum class TaskState { kDrivingLane, kTurning, kTransit, kPaused, kFinished };
constexpr int kNumTaskStates = 5;
/// "driving_lane", "turning", "transit", "paused", "finished".
const char* taskStateName(TaskState t);
std::optional<TaskState> taskStateFromName(const std::string& name);

/// Values equal the orchard_msgs/MissionState OBSTACLE_* strings.
enum class ObstacleBehaviour { kNone, kAvoid, kHalt };
const char* obstacleBehaviourName(ObstacleBehaviour b);  ///< "none", "avoid", "halt"
std::optional<ObstacleBehaviour> obstacleBehaviourFromName(const std::string& name);
/// The stricter of two behaviours (halt > avoid > none).
ObstacleBehaviour stricter(ObstacleBehaviour a, ObstacleBehaviour b);

/// A speed limit in the tables: a number, `treatment` (the tractor's treatment speed) or
/// `max` (the tractor's max speed).
struct SpeedLimit {
  enum class Kind { kValue, kTreatment, kMax };
  Kind kind = Kind::kValue;
  double value = 0.0;
  double resolve(double treatment_speed, double max_speed) const;
};

struct RuleCell {
  SpeedLimit max_speed;
  ObstacleBehaviour obstacle = ObstacleBehaviour::kHalt;
  bool tools = false;        ///< tool engagement allowed
  bool reduced_rpm = false;  ///< engine at reduced rpm whenever stopped (halt, pause) here
};

/// Overlay for a localisation supervisor mode.
struct ModeRule {
  std::string name;
  std::optional<SpeedLimit> max_speed;  ///< cap; nullopt = none
  bool tools = true;                    ///< tools may stay allowed
  bool avoid = true;                    ///< avoidance manoeuvres allowed (else halt)
  bool stop = false;                    ///< stop the tractor (e.g. lost)
};

/// What the rules give for the current situation.
struct Action {
  double max_speed = 0.0;  ///< m/s
  ObstacleBehaviour obstacle = ObstacleBehaviour::kHalt;
  bool tools_allowed = false;
  bool reduced_rpm = false;
  bool stop = false;                   ///< localisation lost (or unknown mode): stand still
  Label semantic = Label::kOpenField;  ///< state whose row was used (the map's when compatible)
  bool semantic_consistent = true;     ///< after the compatibility rule
  std::vector<std::string> reasons;    ///< why something was restricted, human readable
};

class Rules {
 public:
  /// Loads and validates; DataFileError names file, field and value.
  static Rules load(const orchard_common::DataNode& root);
  static Rules loadFile(const std::string& path);
  static Rules loadString(const std::string& yaml, const std::string& source);

  const RuleCell& cell(Label semantic, TaskState task) const;
  /// nullptr for a mode the file does not list.
  const ModeRule* mode(const std::string& name) const;
  const std::vector<ModeRule>& modes() const { return modes_; }
  /// Throws std::invalid_argument naming every mode of `names` the file does not cover (the
  /// nodelet calls it with the localisation supervisor's mode names).
  void requireModes(const std::vector<std::string>& names) const;
  /// The alignment creep without an operator pose (`self_start:`); nullopt: no self-start.
  const std::optional<SelfStartParams>& selfStart() const { return self_start_; }
  /// Stall detection and its alternatives (`stall:`); nullopt: none (the nodelet requires it).
  const std::optional<StallParams>& stall() const { return stall_; }
  /// Passing beside standing obstacles (`passing:`); nullopt: what does not touch the
  /// footprint is passed at the table's speed.
  const std::optional<PassingParams>& passing() const { return passing_; }

  /// The action: the (semantic, task) cell of the map state when the semantic supervisor
  /// declares map and detection consistent (`semantic_consistent`, its table and holds);
  /// otherwise the stricter of both states' cells with the `inconsistent` overlay (no tools). Then
  /// the localisation mode's overlay (an unknown mode is treated as lost). Speeds resolved with the
  /// tractor's treatment and max speed.
  Action evaluate(TaskState task, Label map_state, Label detected, bool semantic_consistent,
                  const std::string& localisation_mode, double treatment_speed,
                  double max_speed) const;

 private:
  std::array<std::array<RuleCell, kNumTaskStates>, orchard_map::kNumLabels> table_{};
  std::vector<ModeRule> modes_;
  ModeRule inconsistent_;
  std::optional<SelfStartParams> self_start_;
  std::optional<StallParams> stall_;
  std::optional<PassingParams> passing_;
};

}  // namespace orchard_mission
