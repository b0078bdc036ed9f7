// Path representation and sampling of straights and arcs.
#include "orchard_mission/path.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "orchard_common/geometry.hpp"

namespace orchard_mission {

double TractorSpec::maxSteeringAngle() const { return std::atan(wheelbase / min_turning_radius); }

Footprint Footprint::of(const TractorSpec& t) {
  Footprint f;
  f.rear = t.rear_overhang;
  f.front = t.length - t.rear_overhang;
  f.half_width = 0.5 * t.width;
  return f;
}

std::vector<Point2> Footprint::corners(const Pose2& pose) const {
  const Point2 u(std::cos(pose.yaw), std::sin(pose.yaw));
  const Point2 n(-u.y(), u.x());
  const Point2 c = pose.p();
  return {c + front * u + half_width * n, c - rear * u + half_width * n,
          c - rear * u - half_width * n, c + front * u - half_width * n};
}

std::size_t Path::indexAt(double s) const {
  if (points.empty()) return 0;
  auto it = std::upper_bound(points.begin(), points.end(), s,
                             [](double v, const PathPoint& p) { return v < p.s; });
  if (it == points.begin()) return 0;
  return static_cast<std::size_t>(it - points.begin()) - 1;
}

PathPoint Path::at(double s) const {
  if (points.empty()) return {};
  if (s <= points.front().s) return points.front();
  if (s >= points.back().s) return points.back();
  const std::size_t i = indexAt(s);
  const PathPoint& a = points[i];
  const PathPoint& b = points[std::min(i + 1, points.size() - 1)];
  const double ds = b.s - a.s;
  const double t = ds > 1e-12 ? (s - a.s) / ds : 0.0;
  PathPoint p = a;
  p.x = a.x + t * (b.x - a.x);
  p.y = a.y + t * (b.y - a.y);
  p.yaw = orchard_common::wrapAngle(a.yaw + t * orchard_common::wrapAngle(b.yaw - a.yaw));
  p.s = s;
  return p;
}

double Path::maxCurvature() const {
  double k = 0.0;
  for (const auto& p : points) k = std::max(k, std::abs(p.curvature));
  return k;
}

bool Path::hasReverse() const {
  return std::any_of(points.begin(), points.end(), [](const PathPoint& p) { return p.reverse; });
}

void Path::append(const Path& other) {
  if (other.points.empty()) return;
  const double s0 = length();
  std::size_t first = 0;
  if (!points.empty()) {
    const PathPoint& last = points.back();
    const PathPoint& o = other.points.front();
    if (std::hypot(o.x - last.x, o.y - last.y) < 1e-6) first = 1;
  }
  for (std::size_t i = first; i < other.points.size(); ++i) {
    PathPoint p = other.points[i];
    p.s += s0 - other.points.front().s;
    points.push_back(p);
  }
}

PathBuilder::PathBuilder(const Pose2& start, double step) : pose_(start), step_(step) {
  if (!(step > 0.0)) throw std::invalid_argument("PathBuilder: step must be > 0");
  path_.points.push_back({start.x, start.y, start.yaw, 0.0, 0.0, false});
}

PathBuilder& PathBuilder::piece(double length, double curvature, bool reverse) {
  if (length < 0.0 || !std::isfinite(length) || !std::isfinite(curvature)) {
    throw std::invalid_argument("PathBuilder::piece: length must be finite and >= 0");
  }
  if (length < 1e-9) return *this;
  const Pose2 p0 = pose_;
  const double travel0 = p0.yaw + (reverse ? M_PI : 0.0);
  const double s0 = path_.points.back().s;
  const int n = std::max(1, static_cast<int>(std::ceil(length / step_ - 1e-9)));
  // The first sample of a piece carries its curvature (the previous piece's end point keeps
  // its own), so curvature changes are attributed to the piece that drives them.
  path_.points.back().curvature = curvature;
  path_.points.back().reverse = reverse;
  for (int i = 1; i <= n; ++i) {
    const double s = length * i / n;
    double x, y, th;
    if (std::abs(curvature) < 1e-12) {
      x = p0.x + s * std::cos(travel0);
      y = p0.y + s * std::sin(travel0);
      th = travel0;
    } else {
      th = travel0 + curvature * s;
      x = p0.x + (std::sin(th) - std::sin(travel0)) / curvature;
      y = p0.y + (std::cos(travel0) - std::cos(th)) / curvature;
    }
    const double yaw = orchard_common::wrapAngle(th - (reverse ? M_PI : 0.0));
    path_.points.push_back({x, y, yaw, curvature, s0 + s, reverse});
  }
  const PathPoint& e = path_.points.back();
  pose_ = {e.x, e.y, e.yaw};
  return *this;
}

}  // namespace orchard_mission
