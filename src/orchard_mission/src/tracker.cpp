// Pure pursuit: curvature = 2 sin(alpha) / L to the path point L ahead (arc length from the
// nearest point), steering = atan(wheelbase * curvature), clamped to the tractor's limit.
#include "orchard_mission/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "orchard_common/geometry.hpp"

namespace orchard_mission {

PathTracker::PathTracker(const TractorSpec& tractor, TrackerParams params)
    : tractor_(tractor), params_(params) {
  if (!(params_.lookahead_min > 0.0) || params_.lookahead_max < params_.lookahead_min ||
      !(params_.max_decel > 0.0) || !(params_.search_window > 0.0) ||
      !(params_.max_reverse_speed > 0.0)) {
    throw std::invalid_argument(
        "PathTracker: lookahead_min > 0, lookahead_max >= min, "
        "max_decel > 0, search_window > 0, max_reverse_speed > 0");
  }
}

void PathTracker::setPath(Path path, double s0) {
  path_ = std::move(path);
  s_ = std::clamp(s0, 0.0, path_.length());
}

TrackerOutput PathTracker::update(const Pose2& pose, double current_speed, double speed_limit) {
  TrackerOutput out;
  if (path_.points.size() < 2) {
    out.finished = true;
    return out;
  }
  const auto& pts = path_.points;
  const Point2 p = pose.p();
  // The driving direction is the progress's (not the nearest point's: at a cusp the forward
  // and the reverse stretch lie side by side), and it ends at the next cusp or the path end.
  auto directionEnd = [&](std::size_t from, bool rev) {
    for (std::size_t i = from; i < pts.size(); ++i)
      if (pts[i].reverse != rev) return pts[i].s;
    return path_.length();
  };
  bool reverse = pts[path_.indexAt(s_)].reverse;
  double stop_s = directionEnd(path_.indexAt(s_), reverse);
  // Progress: nearest segment within [s - 1, s + window] of this direction (never far back,
  // so a path that passes near itself cannot capture the progress, nor across the cusp).
  double best_d = std::numeric_limits<double>::infinity();
  double best_s = s_;
  for (std::size_t i = path_.indexAt(std::max(0.0, s_ - 1.0)); i + 1 < pts.size(); ++i) {
    if (pts[i].s > s_ + params_.search_window || pts[i].s >= stop_s) break;
    const Point2 a(pts[i].x, pts[i].y), b(pts[i + 1].x, pts[i + 1].y);
    const Point2 ab = b - a;
    const double l2 = ab.squaredNorm();
    const double t = l2 > 1e-12 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
    const double d = (a + t * ab - p).norm();
    if (d < best_d) {
      best_d = d;
      best_s = pts[i].s + t * (pts[i + 1].s - pts[i].s);
    }
  }
  s_ = std::min(std::max(s_, best_s), stop_s);
  // At a cusp (reached within the goal tolerance, or passed along the travel direction): the
  // next direction begins.
  if (stop_s < path_.length()) {
    const PathPoint cusp = path_.at(std::max(0.0, stop_s - 1e-6));
    const double travel = cusp.yaw + (reverse ? M_PI : 0.0);
    const double along =
        (p - Point2(cusp.x, cusp.y)).dot(Point2(std::cos(travel), std::sin(travel)));
    if (stop_s - s_ < params_.goal_tolerance || along > -params_.goal_tolerance) {
      s_ = stop_s;
      reverse = pts[path_.indexAt(s_)].reverse;
      stop_s = directionEnd(path_.indexAt(s_), reverse);
    }
  }
  const PathPoint here = path_.at(s_);
  {
    const Point2 d = p - Point2(here.x, here.y);
    const Point2 n(-std::sin(here.yaw), std::cos(here.yaw));
    out.lateral_error = d.dot(n);
    out.heading_error = orchard_common::wrapAngle(pose.yaw - here.yaw);
  }
  out.s = s_;
  const Point2 end(pts.back().x, pts.back().y);
  if (stop_s >= path_.length() && (path_.length() - s_ < params_.goal_tolerance ||
                                   ((end - p).norm() < params_.goal_tolerance &&
                                    path_.length() - s_ < 2.0 * params_.goal_tolerance))) {
    out.finished = true;
    s_ = path_.length();
    return out;
  }
  const double v = std::abs(current_speed);
  const double la =
      std::clamp(params_.lookahead_gain * v, params_.lookahead_min, params_.lookahead_max);
  // Target: la ahead along the path, not across a cusp; beyond the end, the tangent extended.
  const double target_s = std::min(s_ + la, stop_s);
  const PathPoint tp = path_.at(target_s);
  Point2 target(tp.x, tp.y);
  const double short_by = s_ + la - target_s;
  if (short_by > 0.0) {
    const double travel = tp.yaw + (reverse ? M_PI : 0.0);
    target += short_by * Point2(std::cos(travel), std::sin(travel));
  }
  const double travel_yaw = pose.yaw + (reverse ? M_PI : 0.0);
  const Point2 d = target - p;
  const double c = std::cos(travel_yaw), sn = std::sin(travel_yaw);
  const double lx = c * d.x() + sn * d.y();
  const double ly = -sn * d.x() + c * d.y();
  const double dist2 = std::max(lx * lx + ly * ly, 0.25);
  double kappa = 2.0 * ly / dist2;
  const double kmax = 1.0 / tractor_.min_turning_radius;
  kappa = std::clamp(kappa, -kmax, kmax);
  out.curvature = kappa;
  // Travel-direction curvature to steering: reversing, the yaw rate flips sign with speed.
  out.steering_angle = (reverse ? -1.0 : 1.0) * std::atan(tractor_.wheelbase * kappa);
  const double max_steer = tractor_.maxSteeringAngle();
  out.steering_angle = std::clamp(out.steering_angle, -max_steer, max_steer);
  double speed = std::min(speed_limit, tractor_.max_speed);
  const double to_stop = std::max(0.0, stop_s - s_);
  speed =
      std::min(speed, std::max(params_.min_speed, std::sqrt(2.0 * params_.max_decel * to_stop)));
  speed = std::max(0.0, speed);
  if (reverse) speed = std::min(speed, params_.max_reverse_speed);
  if (reverse && tractor_.trailer) speed = 0.0;  // never reverse with a trailer
  out.speed = reverse ? -speed : speed;
  return out;
}

}  // namespace orchard_mission
