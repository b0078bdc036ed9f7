// The mission supervisor's automaton as data (config/mission_automaton.yaml): an ordered list
// of transitions; each tick the first whose conditions all hold (and whose `from` lists the
// current mode, when it has one) gives the next mode, the command for the drive control and
// the path status. Conditions are named facts the supervisor computes (MissionConditions);
// the file chooses how they combine. Validated at load (errors name file, field and value),
// including the safety order: a finished mission, a stop rule (localisation lost), an operator
// call and an obstacle on the path are decided before any transition that moves. ROS-free.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace orchard_common {
class DataNode;
}

namespace orchard_mission {

enum class Command { kContinue, kAvoid, kHalt, kStop };
const char* commandName(Command c);  ///< "continue", "avoid", "halt", "stop"

/// The facts a transition may test (names as in the file).
enum class Condition {
  kFinished,         ///< the mission's last task is done
  kStopRule,         ///< the rules say stop (localisation lost, an unknown mode)
  kPaused,           ///< operator pause
  kOperatorNeeded,   ///< a stall whose alternatives are exhausted: stop and ask the operator
  kStallWait,        ///< a stall being waited out with the engine at idle
  kStallReplan,      ///< a stall: a fresh plan around what blocks is being tried
  kObstacle,         ///< an obstacle on the path within the look-ahead, or a mover about to cross
  kOnPath,           ///< a (static) obstacle on the path
  kMover,            ///< a moving obstacle's predicted track meets the footprint
  kObstacleRecent,   ///< an obstacle within the last clear_time
  kAvoidAllowed,     ///< the rules allow avoidance manoeuvres here
  kAvoidanceFound,   ///< the planner has an avoidance path
  kOnAvoidancePath,  ///< following an avoidance path
};
constexpr int kNumConditions = 13;
const char* conditionName(Condition c);
std::optional<Condition> conditionFromName(const std::string& name);

/// The condition values of one tick.
struct MissionConditions {
  std::array<bool, kNumConditions> value{};
  bool& operator[](Condition c) { return value[static_cast<std::size_t>(c)]; }
  bool operator[](Condition c) const { return value[static_cast<std::size_t>(c)]; }
};

struct Transition {
  std::vector<std::string> from;  ///< modes it applies in; empty: any
  std::vector<Condition> all;     ///< must hold
  std::vector<Condition> none;    ///< must not hold ("!name" in the file)
  std::string mode;
  Command command = Command::kStop;
  std::string path = "none";  ///< direct | avoidance | none (MissionState PATH_*)
  bool idle = false;          ///< engine at reduced rpm while in it, whatever the table says
  bool moves() const { return command == Command::kContinue || command == Command::kAvoid; }
};

class MissionAutomaton {
 public:
  static MissionAutomaton load(const orchard_common::DataNode& root);
  static MissionAutomaton loadFile(const std::string& path);
  static MissionAutomaton loadString(const std::string& yaml, const std::string& source);

  /// The first transition that applies in `mode` with these conditions (the last transition
  /// is unconditional, so one always does).
  const Transition& step(const std::string& mode, const MissionConditions& c) const;
  const std::vector<Transition>& transitions() const { return transitions_; }
  const std::string& initialMode() const { return initial_; }
  /// Every mode a transition leads to, in file order.
  std::vector<std::string> modes() const;

 private:
  std::vector<Transition> transitions_;
  std::string initial_;
};

}  // namespace orchard_mission
