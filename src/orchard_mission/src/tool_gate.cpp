// Tool gate: every condition must hold, checked in a fixed order for a readable reason.
#include "orchard_mission/tool_gate.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace orchard_mission {

ToolGate::ToolGate(const orchard_map::OrchardMap& map, ToolGateParams params)
    : map_(map), params_(std::move(params)) {
  if (!(params_.timeout > 0.0) || params_.tool.empty()) {
    throw std::invalid_argument("ToolGate: timeout must be > 0 and tool non-empty");
  }
}

ToolGateDecision ToolGate::evaluate(const ToolGateInput& in) const {
  auto off = [](const char* why) { return ToolGateDecision{false, why}; };
  auto fresh = [&](double stamp) {
    // A stamp from the future beyond the timeout is as suspicious as an old one.
    return std::isfinite(stamp) && std::abs(in.now - stamp) <= params_.timeout;
  };
  if (!std::isfinite(in.now)) return off("no time");
  if (!fresh(in.rules_stamp)) return off("mission supervisor output stale");
  if (!fresh(in.pose_stamp)) return off("pose stale");
  if (!fresh(in.localisation_stamp)) return off("localisation state stale");
  if (!fresh(in.semantic_stamp)) return off("semantic state stale");
  if (!in.rules_allow) return off("rules do not allow the tool");
  if (!in.mission_wants) return off("mission does not want the tool here");
  if (in.localisation_lost) return off("localisation lost");
  if (!in.semantic_consistent) return off("semantic supervisor inconsistent");
  if (std::find(params_.row_states.begin(), params_.row_states.end(), in.semantic_state) ==
      params_.row_states.end()) {
    return off("not next to tree rows");
  }
  if (!std::isfinite(in.pose.x) || !std::isfinite(in.pose.y)) return off("pose not finite");
  if (!map_.toolAllowedAt(in.pose.p(), params_.tool)) {
    return off("outside every treatment area for the tool");
  }
  // Margins: where the tool will be after the reaction time, and where the estimate may be
  // wrong by 3 sigma, must still be inside (ahead of and behind the pose).
  const double sigma = std::isfinite(in.position_sigma) ? std::max(0.0, in.position_sigma) : 1e9;
  const double slack = params_.position_margin + 3.0 * sigma;
  const double ahead =
      std::abs(std::isfinite(in.speed) ? in.speed : 0.0) * params_.reaction_time + slack;
  const Point2 dir(std::cos(in.pose.yaw), std::sin(in.pose.yaw));
  const double travel = (std::isfinite(in.speed) && in.speed < 0.0) ? -1.0 : 1.0;
  if (!map_.toolAllowedAt(in.pose.p() + travel * ahead * dir, params_.tool) ||
      !map_.toolAllowedAt(in.pose.p() - travel * slack * dir, params_.tool)) {
    return off("too close to the treatment area's border");
  }
  if (in.canopy_known) {
    if (!fresh(in.canopy_stamp)) return off("canopy view stale");
    const double reach = std::abs(std::isfinite(in.speed) ? in.speed : 0.0) * params_.reaction_time;
    if (!(std::isfinite(in.canopy_start) && std::isfinite(in.canopy_end)) ||
        in.canopy_start > reach || in.canopy_end < reach + params_.canopy_margin) {
      return off("no canopy sensed beside the tractor");
    }
  }
  return {true, "on"};
}

}  // namespace orchard_mission
