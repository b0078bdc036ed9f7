// Passing beside standing obstacles: the clearance model and its check along the path.
#include "orchard_mission/passing.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_mission/obstacle_cells.hpp"

namespace orchard_mission {

PassingParams PassingParams::load(const orchard_common::DataNode& n) {
  n.allowOnly({"min_clearance", "min_speed"});
  PassingParams p;
  p.min_clearance = n["min_clearance"].asDouble(0.0, 2.0);
  p.min_speed = n["min_speed"].asDouble(0.01, 2.0);
  return p;
}

void PassingParams::validate() const {
  auto check = [](const char* name, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi))
      throw std::invalid_argument(std::string("passing: ") + name + " = " + std::to_string(v) +
                                  " (must be in [" + std::to_string(lo) + ", " +
                                  std::to_string(hi) + "])");
  };
  check("min_clearance", min_clearance, 0.0, 2.0);
  check("min_speed", min_speed, 0.01, 2.0);
  check("step_speed", step_speed, 0.0, 3.0);
  check("reaction", reaction, 0.0, 5.0);
  check("deceleration", deceleration, 0.05, 10.0);
}

double PassingParams::clearance(double v) const {
  return min_clearance + step_speed * (reaction + std::max(0.0, v) / deceleration);
}

double PassingParams::speedFor(double d) const {
  if (!std::isfinite(d)) return std::numeric_limits<double>::infinity();
  if (d < clearance(min_speed)) return 0.0;
  if (step_speed <= 0.0) return std::numeric_limits<double>::infinity();
  return deceleration * ((d - min_clearance) / step_speed - reaction);
}

double PassingParams::capAt(double d, double ahead) const {
  const double vp = speedFor(d);
  if (!std::isfinite(vp)) return vp;
  // v * reaction + (v^2 - vp^2) / (2 a) = ahead  ->  v
  const double a = deceleration, x = std::max(0.0, ahead);
  const double v = -a * reaction + std::sqrt(a * a * reaction * reaction + vp * vp + 2.0 * a * x);
  return std::max(v, vp);
}

PassingStatus assessPassing(const Path& path, double s_from, double s_to,
                            const ObstacleCells& cells, const Footprint& footprint,
                            const PassingParams& p, double step) {
  PassingStatus st;
  if (path.empty() || cells.size() == 0 || step <= 0.0) return st;
  s_to = std::min(s_to, path.length());
  for (double s = s_from;; s = std::min(s + step, s_to)) {
    const PathPoint q = path.at(s);
    const double d = cells.clearance(q.pose(), footprint);
    if (d < st.clearance) {
      st.clearance = d;
      st.where = {q.x, q.y};
    }
    if (p.speedFor(d) <= 0.0) {
      st.blocked_s = s;
      return st;
    }
    st.speed_cap = std::min(st.speed_cap, p.capAt(d, s - s_from));
    if (s >= s_to) break;
  }
  return st;
}

std::optional<double> courseCollision(const ObstacleCells& cells, const Pose2& pose,
                                      double curvature, double distance, bool reverse,
                                      const Footprint& footprint, double step) {
  if (cells.size() == 0 || step <= 0.0) return std::nullopt;
  const double sign = reverse ? -1.0 : 1.0;
  for (double d = 0.0;; d = std::min(d + step, distance)) {
    Pose2 q = pose;
    const double ds = sign * d;
    if (std::abs(curvature) < 1e-9) {
      q.x += ds * std::cos(pose.yaw);
      q.y += ds * std::sin(pose.yaw);
    } else {
      const double th = pose.yaw + curvature * ds;
      q.x += (std::sin(th) - std::sin(pose.yaw)) / curvature;
      q.y -= (std::cos(th) - std::cos(pose.yaw)) / curvature;
      q.yaw = th;
    }
    if (cells.footprintCollides(q, footprint)) return d;
    if (d >= distance) break;
  }
  return std::nullopt;
}

}  // namespace orchard_mission
