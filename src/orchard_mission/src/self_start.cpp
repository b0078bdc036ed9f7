#include "orchard_mission/self_start.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "orchard_common/data_file.hpp"

namespace orchard_mission {

SelfStartParams SelfStartParams::load(const orchard_common::DataNode& n) {
  n.allowOnly({"speed", "max_distance", "clear_ahead", "side_margin", "semantic"});
  SelfStartParams p;
  p.speed = n["speed"].asDouble(0.05, 1.0);
  p.max_distance = n["max_distance"].asDouble(1.0, 50.0);
  p.clear_ahead = n["clear_ahead"].asDouble(0.5, 20.0);
  p.side_margin = n["side_margin"].asDouble(0.0, 2.0);
  const orchard_common::DataNode s = n["semantic"];
  for (std::size_t i = 0; i < s.size(1); ++i) {
    const auto l = orchard_map::labelFromName(s.at(i).asString());
    if (!l) s.at(i).fail("is not a semantic state (open_field, headland, dense_trees, ...)");
    p.states.push_back(*l);
  }
  return p;
}

bool corridorFree(const ScanView& scan, double x_from, double x_to, double half_width) {
  for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
    const double r = scan.ranges[i];
    if (!std::isfinite(r) || r < scan.range_min || r > scan.range_max) continue;
    const double a =
        scan.angle_min + static_cast<double>(i) * scan.angle_increment + scan.mount_yaw;
    const double x = scan.mount_x + r * std::cos(a);
    const double y = scan.mount_y + r * std::sin(a);
    if (x >= x_from && x <= x_to && std::abs(y) <= half_width) return false;
  }
  return true;
}

SelfStartDecision selfStartStep(const SelfStartParams& p, const SelfStartInput& in) {
  SelfStartDecision d;
  std::ostringstream o;
  o << std::fixed << std::setprecision(1);
  if (!in.initialising) {
    d.status = d.kind = "localised";
    return d;
  }
  if (in.driven >= p.max_distance) {
    d.gave_up = true;
    d.kind = "gave_up";
    o << "self-start: " << in.driven
      << " m of alignment creep gave no pose (no GNSS fix of RTK quality?): waiting for an "
         "operator pose (/initialpose)";
    d.status = o.str();
    return d;
  }
  if (!in.scan_fresh) {
    d.status = "self-start: waiting for a fresh laser scan";
    d.kind = "wait_scan";
    return d;
  }
  if (!in.corridor_free) {
    o << "self-start: waiting, something in the " << (p.max_distance - in.driven + p.clear_ahead)
      << " m ahead";
    d.status = o.str();
    d.kind = "wait_obstacle";
    return d;
  }
  if (in.use_semantic) {
    if (!in.semantic_fresh) {
      d.status = "self-start: waiting for the semantic state";
      d.kind = "wait_semantic";
      return d;
    }
    bool allowed = false;
    for (const auto l : p.states) allowed = allowed || l == in.semantic;
    if (!allowed) {
      d.status = std::string("self-start: no alignment creep in ") +
                 orchard_map::labelName(in.semantic) + " (rules self_start.semantic)";
      d.kind = "no_creep_here";
      return d;
    }
  }
  d.speed = p.speed;
  d.kind = "creep";
  o << "self-start: alignment creep, " << in.driven << " of " << p.max_distance << " m";
  d.status = o.str();
  return d;
}

}  // namespace orchard_mission
