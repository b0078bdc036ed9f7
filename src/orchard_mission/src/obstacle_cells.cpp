#include "orchard_mission/obstacle_cells.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "orchard_common/geometry.hpp"

namespace orchard_mission {

void ObstacleCellParams::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw std::invalid_argument(std::string("obstacle cells: ") + name + " = " +
                                  std::to_string(v) + " must be > 0");
  };
  positive(resolution, "resolution");
  positive(trunk_margin, "trunk_margin");
  if (!std::isfinite(z_min) || !std::isfinite(z_max) || !(z_max > z_min))
    throw std::invalid_argument("obstacle cells: z_max = " + std::to_string(z_max) +
                                " must be above z_min = " + std::to_string(z_min));
  if (!(canopy_bottom_tolerance >= 0.0) || !std::isfinite(canopy_bottom_tolerance))
    throw std::invalid_argument("obstacle cells: canopy_bottom_tolerance = " +
                                std::to_string(canopy_bottom_tolerance) + " must be >= 0");
  if (!(map_margin >= 0.0) || !std::isfinite(map_margin))
    throw std::invalid_argument("obstacle cells: map_margin = " + std::to_string(map_margin) +
                                " must be >= 0");
}

ObstacleCells::ObstacleCells(const orchard_map::OrchardMap& map, ObstacleCellParams params)
    : map_(map), params_(params) {
  params_.validate();
}

std::int64_t ObstacleCells::key(double x, double y) const {
  const auto ix = static_cast<std::int32_t>(std::floor(x / params_.resolution));
  const auto iy = static_cast<std::int32_t>(std::floor(y / params_.resolution));
  return static_cast<std::int64_t>(
      (static_cast<std::uint64_t>(static_cast<std::uint32_t>(ix)) << 32) |
      static_cast<std::uint32_t>(iy));
}

bool ObstacleCells::mapped(double x, double y, double z) const {
  const orchard_common::Point2 p(x, y);
  for (const auto& r : map_.rows()) {
    const double d = orchard_common::distanceToSegment(p, r.start, r.end);
    if (d < r.trunk_radius + params_.trunk_margin) {
      // the nearest planting position's trunk, unless it is missing: between the trunks (a
      // picker at the tree line) a point is something else
      const int n = r.plantingPositions();
      const double along = (p - r.start).dot(r.direction());
      const int k =
          std::clamp(static_cast<int>(std::lround(along / r.tree_spacing)), 0, std::max(0, n - 1));
      const bool missing =
          std::find(r.missing_trees.begin(), r.missing_trees.end(), k) != r.missing_trees.end();
      const Point2 trunk = r.start + r.direction() * (k * r.tree_spacing);
      if (!missing && (p - trunk).norm() < r.trunk_radius + params_.trunk_margin) return true;
    }
    if (d < r.canopy_radius + params_.map_margin &&
        z >= r.canopy_bottom - params_.canopy_bottom_tolerance)
      return true;
  }
  for (const auto& s : map_.structures()) {
    for (std::size_t i = 1; i < s.points.size(); ++i)
      if (orchard_common::distanceToSegment(p, s.points[i - 1], s.points[i]) <
          params_.map_margin + 0.5 * params_.resolution)
        return true;
  }
  return false;
}

std::size_t ObstacleCells::update(const std::vector<Eigen::Vector3d>& points) {
  clear();
  for (const auto& q : points) {
    if (!q.allFinite() || q.z() < params_.z_min || q.z() > params_.z_max) continue;
    const std::int64_t k = key(q.x(), q.y());
    if (cells_.count(k)) continue;
    if (mapped(q.x(), q.y(), q.z())) continue;
    addKey(k);
  }
  return cells_.size();
}

ObstacleCells ObstacleCells::without(const Pose2& pose, const Footprint& fp, double margin) const {
  ObstacleCells out(map_, params_);
  out.margin_ = margin_;
  for (const Point2& q : centres_)
    if (!touches(q, pose, fp, margin)) out.insert(q);
  return out;
}

bool ObstacleCells::insert(const Point2& centre) {
  const std::int64_t k = key(centre.x(), centre.y());
  if (cells_.count(k)) return false;
  addKey(k);
  return true;
}

void ObstacleCells::addKey(std::int64_t k) {
  cells_.insert(k);
  const auto u = static_cast<std::uint64_t>(k);
  const auto ix = static_cast<std::int32_t>(static_cast<std::uint32_t>(u >> 32));
  const auto iy = static_cast<std::int32_t>(static_cast<std::uint32_t>(u & 0xffffffffULL));
  centres_.emplace_back((ix + 0.5) * params_.resolution, (iy + 0.5) * params_.resolution);
}

bool ObstacleCells::touches(const Point2& q, const Pose2& pose, const Footprint& fp,
                            double grow) const {
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const double dx = q.x() - pose.x, dy = q.y() - pose.y;
  const double lx = c * dx + s * dy, ly = -s * dx + c * dy;
  const double g = 0.5 * params_.resolution + grow;
  return lx >= -fp.rear - g && lx <= fp.front + g && std::abs(ly) <= fp.half_width + g;
}

bool ObstacleCells::occupied(double x, double y) const { return cells_.count(key(x, y)) > 0; }

bool ObstacleCells::footprintCollides(const Pose2& pose, const Footprint& fp) const {
  for (const Point2& q : centres())
    if (touches(q, pose, fp, margin_)) return true;
  return false;
}

double ObstacleCells::clearance(const Pose2& pose, const Footprint& fp) const {
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw), h = 0.5 * params_.resolution;
  double best = std::numeric_limits<double>::infinity();
  for (const Point2& q : centres()) {
    const double dx = q.x() - pose.x, dy = q.y() - pose.y;
    const double lx = c * dx + s * dy, ly = -s * dx + c * dy;
    const double ex = std::max(-fp.rear - h - lx, lx - fp.front - h);
    const double ey = std::abs(ly) - fp.half_width - h;
    best = std::min(best, std::hypot(std::max(ex, 0.0), std::max(ey, 0.0)));
  }
  return best;
}

}  // namespace orchard_mission
