// Default coverage route (serpentine with row skipping) and a pure-pursuit follower.
//
// Route construction:
//  1.-2. The lane order and directions are orchard_map::coverageOrder (orchard_map/coverage.hpp:
//     blocks of adjacent parallel lanes, Held-Karp order with lanes >= 2R apart, skip-one),
//     shared with the mission's default mission.
//  3. Each lane is driven along its full centre line, extended by lead_in beyond both row
//     ends. Turns: both lanes are extended straight into the headland up to a common level
//     past the ends of every row the turn crosses, then joined by the shortest Dubins path
//     of radius turning_radius (OMPL's DubinsStateSpace): arcs of that radius and straights
//     (RSR/LSL = two quarter arcs with a straight between for lanes >= 2R apart).
//  4. Points are sampled every `spacing` m of arc length along the analytic path.
#include "orchard_sim/route.hpp"

#include "orchard_map/coverage.hpp"

#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/DubinsStateSpace.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "orchard_common/geometry.hpp"

namespace orchard_sim {

double Route::length() const {
  double l = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) l += (points[i].p - points[i - 1].p).norm();
  return l;
}

namespace {

using orchard_map::Lane;
using orchard_map::OrchardMap;

constexpr double kParallelCos = 0.9998;  // ~1 deg
// Straight driven in the headland between a turn's arcs and a lane's lead-in (both ways):
// a path follower has to settle after the arc before the rows. Pure pursuit with a 3 m
// lookahead leaves 0.16 m of lateral error 4 m after a 4.5 m arc, 0.05 m after 8 m.
constexpr double kApproach = 4.0;

struct Pose {
  Point2 p{0.0, 0.0};
  double yaw = 0.0;
};

Point2 heading(double yaw) { return Point2(std::cos(yaw), std::sin(yaw)); }

// Samples an analytic path (straights and arcs) every `spacing` m of arc length.
class PathSampler {
 public:
  PathSampler(const OrchardMap& map, const RouteParams& params, Route& route)
      : map_(map), params_(params), route_(route) {}

  void start(const Pose& pose, double speed, int task, const Lane* lane) {
    pose_ = pose;
    emit(pose_.p, speed, task, lane);
    since_last_ = 0.0;
  }
  void snap(const Pose& pose) { pose_ = pose; }
  const Pose& pose() const { return pose_; }

  /// curvature: signed (+ = left), 0 for a straight.
  void piece(double length, double curvature, double speed, int task, const Lane* lane) {
    if (length <= 0.0) return;
    const Pose p0 = pose_;
    double s = params_.spacing - since_last_;
    for (; s <= length + 1e-9; s += params_.spacing) {
      emit(at(p0, s, curvature).p, speed, task, lane);
    }
    since_last_ = length - (s - params_.spacing);
    pose_ = at(p0, length, curvature);
    last_speed_ = speed;
    last_task_ = task;
  }

  void finish() {
    if (since_last_ > 1e-3) emit(pose_.p, last_speed_, last_task_, nullptr);
  }

 private:
  static Pose at(const Pose& p0, double s, double k) {
    Pose p;
    if (std::abs(k) < 1e-12) {
      p.p = p0.p + s * heading(p0.yaw);
      p.yaw = p0.yaw;
    } else {
      const double dyaw = k * s;
      p.p = p0.p + Point2(std::sin(p0.yaw + dyaw) - std::sin(p0.yaw),
                          std::cos(p0.yaw) - std::cos(p0.yaw + dyaw)) /
                       k;
      p.yaw = p0.yaw + dyaw;
    }
    return p;
  }

  void emit(const Point2& p, double speed, int task, const Lane* lane) {
    RoutePoint rp;
    rp.p = p;
    rp.speed = speed;
    rp.task = task;
    if (lane) {
      // Sprayer only inside the rows' extent of a lane, and only where a treatment area
      // allows the sprayer; never in the lead-in/out or the headland.
      const double along = (p - lane->start).dot(lane->direction());
      rp.spray = along >= 0.0 && along <= lane->length() && map_.toolAllowedAt(p, "sprayer");
    }
    route_.points.push_back(rp);
  }

  const OrchardMap& map_;
  const RouteParams& params_;
  Route& route_;
  Pose pose_;
  double since_last_ = 0.0;
  double last_speed_ = 0.0;
  int last_task_ = 0;
};

bool parallel(const Lane& a, const Lane& b) {
  return std::abs(a.direction().dot(b.direction())) > kParallelCos;
}

// Appends the shortest Dubins path from `a` to `b` (OMPL) to the sampler.
void appendDubins(PathSampler& sampler, const Pose& a, const Pose& b, double radius, double speed,
                  int task) {
  const auto space = std::make_shared<ompl::base::DubinsStateSpace>(radius);
  ompl::base::ScopedState<ompl::base::SE2StateSpace> s1(space), s2(space);
  s1->setXY(a.p.x(), a.p.y());
  s1->setYaw(a.yaw);
  s2->setXY(b.p.x(), b.p.y());
  s2->setYaw(b.yaw);
  const auto path = space->dubins(s1.get(), s2.get());
  for (int i = 0; i < 3; ++i) {
    const double len = path.length_[i] * radius;
    double k = 0.0;
    if (path.type_[i] == ompl::base::DubinsStateSpace::DUBINS_LEFT) k = 1.0 / radius;
    if (path.type_[i] == ompl::base::DubinsStateSpace::DUBINS_RIGHT) k = -1.0 / radius;
    sampler.piece(len, k, speed, task, nullptr);
  }
  const Pose& end = sampler.pose();
  if ((end.p - b.p).norm() > 1e-3 || std::abs(orchard_common::wrapAngle(end.yaw - b.yaw)) > 1e-3) {
    throw std::logic_error("makeSerpentineRoute: Dubins turn does not reach its target pose");
  }
  sampler.snap(b);
}

Pose laneEntry(const Lane& l, bool forward, double lead_in) {
  const Point2 u = l.direction();
  if (forward) return {l.start - lead_in * u, std::atan2(u.y(), u.x())};
  return {l.end + lead_in * u, std::atan2(-u.y(), -u.x())};
}
Pose laneExit(const Lane& l, bool forward, double lead_in) {
  const Point2 u = l.direction();
  if (forward) return {l.end + lead_in * u, std::atan2(u.y(), u.x())};
  return {l.start - lead_in * u, std::atan2(-u.y(), -u.x())};
}

}  // namespace

Route makeSerpentineRoute(const OrchardMap& map, const RouteParams& params) {
  if (!(params.turning_radius > 0.0) || !(params.spacing > 0.0) || params.spacing > 0.5 ||
      !(params.lane_speed > 0.0) || !(params.headland_speed > 0.0) || params.lead_in < 0.0) {
    throw std::invalid_argument(
        "makeSerpentineRoute: turning_radius, speeds > 0, 0 < spacing <= 0.5 m, lead_in >= 0");
  }
  Route route;
  const auto& lanes = map.lanes();
  if (lanes.empty()) return route;
  const double two_r = 2.0 * params.turning_radius;

  // Lane order and driving directions (shared with the mission's default mission).
  const std::vector<orchard_map::LaneDrive> drives =
      orchard_map::coverageOrder(map, params.turning_radius);

  // Path.
  PathSampler sampler(map, params, route);
  for (std::size_t k = 0; k < drives.size(); ++k) {
    const Lane& l = lanes[drives[k].lane];
    const Pose entry = laneEntry(l, drives[k].forward, params.lead_in);
    if (k == 0) {
      route.tasks.push_back("lane " + l.id);
      sampler.start(entry, params.lane_speed, 0, &l);
    } else {
      const Lane& prev = lanes[drives[k - 1].lane];
      const Pose exit = laneExit(prev, drives[k - 1].forward, params.lead_in);
      const int task = static_cast<int>(route.tasks.size());
      route.tasks.push_back("turn " + prev.id + " -> " + l.id);
      if (parallel(prev, l) && heading(exit.yaw).dot(heading(entry.yaw)) < 0.0) {
        // Common headland level: past both lane ends and past the ends (on this side) of
        // every row the turn crosses (an omega turn bulges up to 2R beyond the lanes).
        const Point2 h = heading(exit.yaw);
        const Point2 n(-h.y(), h.x());
        const double ca = n.dot(exit.p), cb = n.dot(entry.p);
        const double margin = std::abs(ca - cb) < two_r - 1e-6 ? two_r + 1.0 : 0.0;
        const double lo = std::min(ca, cb) - margin, hi = std::max(ca, cb) + margin;
        double level = std::max(h.dot(exit.p), h.dot(entry.p)) + kApproach;
        for (const auto& row : map.rows()) {
          if (std::abs(row.direction().dot(h)) < kParallelCos) continue;
          const double cr = n.dot(row.start);
          if (cr <= lo + 0.1 || cr >= hi - 0.1) continue;
          level = std::max(level,
                           std::max(h.dot(row.start), h.dot(row.end)) + params.lead_in + kApproach);
        }
        const double ext_a = level - h.dot(exit.p), ext_b = level - h.dot(entry.p);
        sampler.piece(ext_a, 0.0, params.headland_speed, task, nullptr);
        const Pose b_high{entry.p - ext_b * heading(entry.yaw), entry.yaw};
        appendDubins(sampler, sampler.pose(), b_high, params.turning_radius, params.headland_speed,
                     task);
        sampler.piece(ext_b, 0.0, params.headland_speed, task, nullptr);
      } else {
        appendDubins(sampler, sampler.pose(), entry, params.turning_radius, params.headland_speed,
                     task);
      }
      sampler.snap(entry);
      route.tasks.push_back("lane " + l.id);
    }
    const int lane_task = static_cast<int>(route.tasks.size()) - 1;
    sampler.piece(l.length() + 2.0 * params.lead_in, 0.0, params.lane_speed, lane_task, &l);
  }
  sampler.finish();
  return route;
}

// ------------------------------------------------------------------ pure pursuit

RouteFollower::RouteFollower(const Route& route, double wheelbase, double lookahead)
    : route_(route), wheelbase_(wheelbase), lookahead_(lookahead) {
  if (!(wheelbase > 0.0) || !(lookahead > 0.0)) {
    throw std::invalid_argument("RouteFollower: wheelbase and lookahead must be > 0");
  }
}

Route prependApproach(const Route& route, const std::vector<Point2>& waypoints,
                      const RouteParams& params, double lead) {
  if (waypoints.empty() || route.points.size() < 2) return route;
  Route out;
  out.tasks = route.tasks;
  out.tasks.push_back("approach");
  const int task = static_cast<int>(out.tasks.size()) - 1;
  const Point2 a = route.points[0].p;
  const Point2 dir = (route.points[1].p - a).normalized();
  std::vector<Point2> corners = waypoints;
  corners.push_back(a - lead * dir);
  corners.push_back(a);
  auto emit = [&](const Point2& p) {
    RoutePoint rp;
    rp.p = p;
    rp.speed = params.headland_speed;
    rp.task = task;
    out.points.push_back(rp);
  };
  emit(corners[0]);
  for (std::size_t i = 1; i < corners.size(); ++i) {
    const Point2 d = corners[i] - corners[i - 1];
    const double len = d.norm();
    const int n = static_cast<int>(std::ceil(len / params.spacing));
    for (int k = 1; k <= n; ++k) emit(corners[i - 1] + d * (static_cast<double>(k) / n));
  }
  out.points.pop_back();  // the route's first point follows
  out.points.insert(out.points.end(), route.points.begin(), route.points.end());
  return out;
}

RouteFollower::Command RouteFollower::update(double x, double y, double yaw) {
  Command cmd;
  const auto& pts = route_.points;
  if (pts.empty()) {
    cmd.finished = true;
    return cmd;
  }
  const Point2 p(x, y);
  const std::size_t n = pts.size();

  // Progress: nearest point in a window ahead of the current index (never backwards, and
  // never further than the window, so a route passing near itself cannot capture it).
  const double window = lookahead_ + 2.0;
  {
    std::size_t best = index_;
    double best_d = (pts[index_].p - p).norm();
    double s = 0.0;
    for (std::size_t i = index_ + 1; i < n && s < window; ++i) {
      s += (pts[i].p - pts[i - 1].p).norm();
      const double d = (pts[i].p - p).norm();
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    index_ = best;
  }

  // Finished: at the last point (within 1 m) with the progress at the end of the route.
  double remaining = 0.0;
  for (std::size_t i = index_ + 1; i < n && remaining < 2.0; ++i) {
    remaining += (pts[i].p - pts[i - 1].p).norm();
  }
  const RoutePoint& here = pts[index_];
  cmd.task = here.task;
  if (remaining < 2.0 && (pts.back().p - p).norm() < 1.0) {
    index_ = n - 1;
    cmd.finished = true;
    cmd.task = pts.back().task;
    return cmd;
  }

  // Lookahead target: first point ahead at least `lookahead` away (bounded arc length).
  std::size_t target = index_;
  double speed = here.speed;
  {
    double s = 0.0;
    for (std::size_t i = index_ + 1; i < n; ++i) {
      s += (pts[i].p - pts[i - 1].p).norm();
      target = i;
      speed = std::min(speed, pts[i].speed);  // slow down before a slower part
      if ((pts[i].p - p).norm() >= lookahead_ || s > 2.0 * lookahead_) break;
    }
  }
  const Point2 d = pts[target].p - p;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double lx = c * d.x() + s * d.y();
  const double ly = -s * d.x() + c * d.y();
  const double dist2 = std::max(lx * lx + ly * ly, 0.25);
  const double curvature = 2.0 * ly / dist2;  // pure pursuit: 2 sin(alpha) / D
  cmd.steering = std::atan(curvature * wheelbase_);
  cmd.speed = speed;
  cmd.spray = here.spray;
  return cmd;
}

}  // namespace orchard_sim
