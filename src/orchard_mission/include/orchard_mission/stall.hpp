// Stalls as events (mission_rules.yaml `stall:`): no progress along the mission path for a
// time that depends on the semantic state -> the alternatives the rules list for that state
// are tried in turn, each for that time (replan: a fresh plan round what blocks; wait_idle:
// wait with the engine at idle while something blocks; next_task: take the next task first and
// come back to the blocked lane at the end, deferLane), and when none is left the tractor
// stops and asks the operator. Progress of min_progress metres ends the stall. ROS-free; time
// from the input stamps.
#pragma once

#include <array>
#include <deque>
#include <string>
#include <utility>
#include <vector>

#include "orchard_map/orchard_map.hpp"

namespace orchard_common {
class DataNode;
}

namespace orchard_mission {

enum class StallAction { kReplan, kWaitIdle, kNextTask, kAskOperator };
/// "replan", "wait_idle", "next_task", "ask_operator"
const char* stallActionName(StallAction a);

struct StallRule {
  double timeout = 30.0;             ///< s without progress before a stall, and per alternative
  std::vector<StallAction> actions;  ///< tried in order; the last is ask_operator
};

struct StallParams {
  double min_progress = 0.5;  ///< m along the mission path that count as progress
  std::array<StallRule, orchard_map::kNumLabels> by_state;
  /// `stall:` of the rules file (validated: file, field, value).
  static StallParams load(const orchard_common::DataNode& n);
  const StallRule& rule(orchard_map::Label l) const {
    return by_state.at(static_cast<std::size_t>(static_cast<int>(l) - 1));
  }
};

struct StallStatus {
  bool stalled = false;
  double since = 0.0;     ///< stamp of the last progress (the stall's start)
  double duration = 0.0;  ///< s without progress
  int attempt = -1;       ///< index into the state's actions; -1: not stalled
  StallAction action = StallAction::kAskOperator;  ///< when stalled
  std::string reason;  ///< what blocked when the stall began, and what is tried
  int count = 0;       ///< stalls so far
};

class StallMonitor {
 public:
  explicit StallMonitor(StallParams p) : p_(std::move(p)) {}
  /// One tick: progress (m along the mission path), the semantic state that sets the timeout,
  /// what blocks now ("" if nothing is known), whether the mission is active (not finished,
  /// paused or stopped by a rule: then no stall is counted).
  const StallStatus& update(double stamp, double progress, orchard_map::Label state,
                            const std::string& blocking, bool active);
  /// The operator resumed: forget the stall and count from now.
  void resume(double stamp);
  /// The current alternative can do nothing here (e.g. next_task between the rows): the next
  /// one now, not after its timeout.
  void skip(double stamp);
  /// A new mission path replaced the old one (next_task): the stall is resolved and progress
  /// counts from `progress` on the new path.
  void restart(double stamp, double progress);
  const StallStatus& status() const { return s_; }
  const StallParams& params() const { return p_; }

 private:
  StallParams p_;
  StallStatus s_;
  bool started_ = false;
  double best_ = 0.0;       ///< progress at the last progress event
  double best_t_ = 0.0;     ///< its stamp
  double attempt_t_ = 0.0;  ///< start of the current alternative
  orchard_map::Label state_ = orchard_map::Label::kOpenField;  ///< where the stall began
  std::string blocking_;                                       ///< what blocked when it began
  void describe();
  void advance(double stamp);  ///< the state's next alternative, from `stamp`
};

/// Mean progress speed over a sliding window of the last `window` seconds: the expected end.
class ProgressRate {
 public:
  explicit ProgressRate(double window = 60.0) : window_(window) {}
  void update(double stamp, double progress);
  /// s to cover `remaining` m at the window's mean speed; -1 when unknown (under a quarter of
  /// the window seen, or no progress in it).
  double eta(double remaining) const;

 private:
  double window_;
  std::deque<std::pair<double, double>> q_;  // (stamp, progress)
};

}  // namespace orchard_mission
