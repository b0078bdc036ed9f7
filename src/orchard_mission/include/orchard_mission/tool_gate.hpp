// The last safety barrier for an implement (the sprayer, /implement/sprayer): ON only if
//   the rules allow the tool now, AND the mission wants it here, AND the pose is inside a
//   treatment area whose tools include it (OrchardMap::toolAllowedAt), AND the semantic state
//   is a row state, AND the localisation is not lost, AND the semantic supervisor is
//   consistent, AND every input is fresh (stamp within timeout of `now`), AND - when the
//   sensors' view of the canopy is given - the tree walls beside the tractor (the semantic
//   level's wall indicators, independent of the pose estimate) have begun and go on for the
//   reaction distance plus canopy_margin ahead (a canopy-sensing sprayer: no spray past the
//   last tree, whatever the map and the localiser say);
// otherwise OFF, with the first failing condition as the reason. ROS-free; time from the
// arguments.
#pragma once

#include <string>
#include <vector>

#include "orchard_map/orchard_map.hpp"
#include "orchard_mission/path.hpp"

namespace orchard_mission {

struct ToolGateParams {
  std::string tool = "sprayer";
  double timeout = 0.5;  ///< s an input may be old
  /// Safety margins at the treatment area's border: the tool must stay inside for
  /// `reaction_time` more of driving (command latency + the valve's dead-man) and by
  /// `position_margin` + 3 sigma of the position estimate, ahead of and behind the pose.
  double reaction_time = 0.5;    ///< s
  double position_margin = 0.3;  ///< m
  /// m beyond the reaction distance the sensed canopy must go on ahead of base_link
  double canopy_margin = 0.3;
  /// Semantic states next to tree rows (spraying in open field or headland is a fault).
  std::vector<orchard_map::Label> row_states = {orchard_map::Label::kDenseTrees,
                                                orchard_map::Label::kSparseTrees,
                                                orchard_map::Label::kEndOfRow};
};

struct ToolGateInput {
  double now = 0.0;           ///< s
  bool rules_allow = false;   ///< MissionSupervisor output tools_allowed
  bool mission_wants = true;  ///< the task's segments / auto want the tool here
  double rules_stamp = 0.0;
  Pose2 pose;                   ///< estimated base_link pose in the map frame
  double speed = 0.0;           ///< m/s, estimated (sign: forward +)
  double position_sigma = 0.0;  ///< m, 1-sigma of the position estimate
  double pose_stamp = 0.0;
  bool localisation_lost = true;
  double localisation_stamp = 0.0;
  orchard_map::Label semantic_state = orchard_map::Label::kOpenField;
  /// Consistency after the rules' compatibility pairs (Action::semantic_consistent): dense
  /// trees detected as sparse trees still counts as consistent (SPEC.md).
  bool semantic_consistent = false;
  double semantic_stamp = 0.0;
  /// The sensed tree walls (orchard_semantic y_wall_start / y_wall_end: m along the row from
  /// base_link to where the corridor starts / ends; clipped at +-6 m). Not used when
  /// canopy_known is false (no semantic level).
  bool canopy_known = false;
  double canopy_start = 0.0;
  double canopy_end = 0.0;
  double canopy_stamp = 0.0;
};

struct ToolGateDecision {
  bool on = false;
  std::string reason;  ///< "on", or the first condition that failed
};

class ToolGate {
 public:
  ToolGate(const orchard_map::OrchardMap& map, ToolGateParams params = {});
  ToolGateDecision evaluate(const ToolGateInput& in) const;
  const ToolGateParams& params() const { return params_; }

 private:
  const orchard_map::OrchardMap& map_;
  ToolGateParams params_;
};

}  // namespace orchard_mission
