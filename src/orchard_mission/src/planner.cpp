// OMPL route planning: Dubins / Reeds-Shepp curves, headland turns, avoidance routes, and
// collision checking of the tractor footprint against the map and an obstacle query.
//
// Curves: OMPL's DubinsStateSpace::dubins / ReedsSheppStateSpace::reedsShepp give the segment
// types and lengths of the shortest curve; they are sampled analytically (PathBuilder), so
// every path point carries the exact curvature (0 or +-1/R) and driving direction.
// Sampling planner: RRT (Dubins) / RRT-Connect (Reeds-Shepp) in the same state space (the steering
// function is the curve), inside the start/goal box grown by bounds_margin and clipped to the map
// bounds, each run stopped at its first exact solution or max_iterations, all runs within
// time_limit (the only wall-clock use); every solution is simplified (PathSimplifier), re-sampled
// as curves between its vertices and re-checked; the shortest of `restarts` runs is returned.
#include "orchard_mission/planner.hpp"

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/DubinsStateSpace.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>

#include "orchard_common/geometry.hpp"

namespace orchard_mission {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using orchard_map::Lane;
using orchard_map::OrchardMap;

const char* statusName(AvoidanceResult::Status s) {
  switch (s) {
    case AvoidanceResult::Status::kDirect:
      return "direct";
    case AvoidanceResult::Status::kAvoidance:
      return "avoidance";
    case AvoidanceResult::Status::kNone:
      return "none";
  }
  return "?";
}

namespace {

double cross(const Point2& a, const Point2& b) { return a.x() * b.y() - a.y() * b.x(); }

bool segmentsIntersect(const Point2& p1, const Point2& p2, const Point2& q1, const Point2& q2) {
  const Point2 r = p2 - p1, s = q2 - q1;
  const double d = cross(r, s);
  if (std::abs(d) < 1e-12) return false;  // parallel: the distance test covers touching
  const double t = cross(q1 - p1, s) / d;
  const double u = cross(q1 - p1, r) / d;
  return t >= 0.0 && t <= 1.0 && u >= 0.0 && u <= 1.0;
}

// Point inside a convex polygon given counter-clockwise.
bool insideConvex(const std::vector<Point2>& poly, const Point2& p) {
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Point2& a = poly[i];
    const Point2& b = poly[(i + 1) % poly.size()];
    if (cross(b - a, p - a) < 0.0) return false;
  }
  return true;
}

// Distance between the rectangle (corners, CCW) and the segment [a, b]; 0 when they overlap.
double rectSegmentDistance(const std::vector<Point2>& rect, const Point2& a, const Point2& b) {
  if (insideConvex(rect, a) || insideConvex(rect, b)) return 0.0;
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < rect.size(); ++i) {
    const Point2& c = rect[i];
    const Point2& e = rect[(i + 1) % rect.size()];
    if (segmentsIntersect(c, e, a, b)) return 0.0;
    d = std::min({d, orchard_common::distanceToSegment(a, c, e),
                  orchard_common::distanceToSegment(b, c, e),
                  orchard_common::distanceToSegment(c, a, b)});
  }
  return d;
}

// Distance from a point to the rectangle (0 inside).
double rectPointDistance(const std::vector<Point2>& rect, const Point2& p) {
  if (insideConvex(rect, p)) return 0.0;
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < rect.size(); ++i) {
    d = std::min(d, orchard_common::distanceToSegment(p, rect[i], rect[(i + 1) % rect.size()]));
  }
  return d;
}

// The sampler's wall-clock cap for one call, restored when it returns.
struct ScopedBudget {
  ScopedBudget(double& limit, double value) : limit_(limit), saved_(limit) { limit_ = value; }
  ~ScopedBudget() { limit_ = saved_; }
  ScopedBudget(const ScopedBudget&) = delete;
  ScopedBudget& operator=(const ScopedBudget&) = delete;
  double& limit_;
  double saved_;
};

void seedOnce(unsigned seed) {
  static std::once_flag flag;
  std::call_once(flag, [seed] {
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(seed);
  });
}

// The shortest curve between two SE2 states of `space` as a sampled path.
Path curveIn(const ob::StateSpacePtr& space, bool reeds_shepp, double radius, const Pose2& a,
             const ob::State* sa, const ob::State* sb, double step) {
  PathBuilder b(a, step);
  if (reeds_shepp) {
    const auto* rs = space->as<ob::ReedsSheppStateSpace>();
    const auto path = rs->reedsShepp(sa, sb);
    for (int i = 0; i < 5; ++i) {
      const auto type = path.type_[i];
      if (type == ob::ReedsSheppStateSpace::RS_NOP) continue;
      const double len = path.length_[i] * radius;
      const bool reverse = len < 0.0;
      double k = 0.0;
      if (type == ob::ReedsSheppStateSpace::RS_LEFT) k = 1.0 / radius;
      if (type == ob::ReedsSheppStateSpace::RS_RIGHT) k = -1.0 / radius;
      // Backwards on a left arc the heading decreases: in travel terms the curve turns right.
      b.piece(std::abs(len), reverse ? -k : k, reverse);
    }
  } else {
    const auto* ds = space->as<ob::DubinsStateSpace>();
    const auto path = ds->dubins(sa, sb);
    for (int i = 0; i < 3; ++i) {
      double k = 0.0;
      if (path.type_[i] == ob::DubinsStateSpace::DUBINS_LEFT) k = 1.0 / radius;
      if (path.type_[i] == ob::DubinsStateSpace::DUBINS_RIGHT) k = -1.0 / radius;
      b.piece(path.length_[i] * radius, k, false);
    }
  }
  return b.take();
}

}  // namespace

bool ObstacleQuery::footprintCollides(const Pose2& pose, const Footprint& f) const {
  const double res = std::max(resolution(), 0.02);
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const int nx = std::max(1, static_cast<int>(std::ceil((f.front + f.rear) / res)));
  const int ny = std::max(1, static_cast<int>(std::ceil(2.0 * f.half_width / res)));
  for (int i = 0; i <= nx; ++i) {
    const double lx = -f.rear + (f.front + f.rear) * i / nx;
    for (int j = 0; j <= ny; ++j) {
      const double ly = -f.half_width + 2.0 * f.half_width * j / ny;
      if (occupied(pose.x + c * lx - s * ly, pose.y + s * lx + c * ly)) return true;
    }
  }
  return false;
}

bool DiscObstacles::occupied(double x, double y) const {
  for (const auto& d : discs_) {
    if ((d.centre - Point2(x, y)).norm() <= d.radius) return true;
  }
  return false;
}

bool DiscObstacles::footprintCollides(const Pose2& pose, const Footprint& f) const {
  if (discs_.empty()) return false;
  const auto rect = f.corners(pose);
  const double reach = std::hypot(std::max(f.front, f.rear), f.half_width);
  for (const auto& d : discs_) {
    if ((d.centre - pose.p()).norm() > reach + d.radius) continue;
    if (rectPointDistance(rect, d.centre) <= d.radius) return true;
  }
  return false;
}

Planner::Planner(const OrchardMap& map, const TractorSpec& tractor, PlannerParams params)
    : map_(map), tractor_(tractor), params_(params), footprint_(Footprint::of(tractor)) {
  if (!(params_.step > 0.0) || !(params_.check_step > 0.0) || params_.clearance < 0.0 ||
      !(params_.time_limit > 0.0) || !(params_.mission_time_limit >= params_.time_limit) ||
      params_.max_iterations == 0 || params_.restarts == 0 || !(params_.avoid_min_ahead > 0.0) ||
      params_.avoid_max_ahead < params_.avoid_min_ahead || params_.avoid_return < 0.0) {
    throw std::invalid_argument(
        "Planner: step, check_step, time_limit, max_iterations, avoid_min_ahead must be > 0, "
        "mission_time_limit >= time_limit, avoid_max_ahead >= avoid_min_ahead, clearance, "
        "avoid_return >= 0");
  }
  time_limit_ = params_.time_limit;
  seedOnce(params_.seed);
  for (const auto& r : map.rows()) {
    map_segments_.push_back({r.start, r.end, r.trunk_radius + params_.clearance});
  }
  for (const auto& st : map.structures()) {
    for (std::size_t i = 1; i < st.points.size(); ++i) {
      map_segments_.push_back({st.points[i - 1], st.points[i], params_.clearance});
    }
  }
  if (params_.geofence_margin >= 0.0 && !map.zones().empty())
    fence_.emplace(map, params_.geofence_margin);
}

bool Planner::pathLeavesGeofence(const Path& path) const {
  if (!fence_) return false;
  return firstSample(path, 0.0, path.length(),
                     [this](const Pose2& p) { return outsideGeofence(p); })
      .has_value();
}

bool Planner::outsideGeofence(const Pose2& pose) const {
  if (!fence_) return false;
  for (const auto& c : footprint_.corners(pose))
    if (!fence_->contains(c)) return true;
  return false;
}

Planner::~Planner() = default;

bool Planner::collidesWithMap(const Pose2& pose) const {
  const auto rect = footprint_.corners(pose);
  const double reach =
      std::hypot(std::max(footprint_.front, footprint_.rear), footprint_.half_width);
  for (const auto& seg : map_segments_) {
    if (orchard_common::distanceToSegment(pose.p(), seg.a, seg.b) > reach + seg.radius) continue;
    if (rectSegmentDistance(rect, seg.a, seg.b) < seg.radius) return true;
  }
  return outsideGeofence(pose);
}

bool Planner::collides(const Pose2& pose) const {
  if (collidesWithMap(pose)) return true;
  return obstacles_ && obstacles_->footprintCollides(pose, footprint_);
}

bool Planner::pathCollides(const Path& path) const {
  return firstCollision(path, 0.0, path.length()).has_value();
}

std::optional<double> Planner::firstSample(const Path& path, double s_from, double s_to,
                                           const std::function<bool(const Pose2&)>& hit) const {
  if (path.empty()) return std::nullopt;
  s_from = std::clamp(s_from, 0.0, path.length());
  s_to = std::clamp(s_to, s_from, path.length());
  for (double s = s_from;; s += params_.check_step) {
    const double ss = std::min(s, s_to);
    if (hit(path.at(ss).pose())) return ss;
    if (ss >= s_to) break;
  }
  return std::nullopt;
}

std::optional<double> Planner::firstCollision(const Path& path, double s_from, double s_to) const {
  return firstSample(path, s_from, s_to, [this](const Pose2& p) { return collides(p); });
}

Path Planner::curve(const Pose2& a, const Pose2& b) const {
  const double r = tractor_.min_turning_radius;
  ob::StateSpacePtr space;
  if (reverseAllowed()) {
    space = std::make_shared<ob::ReedsSheppStateSpace>(r);
  } else {
    space = std::make_shared<ob::DubinsStateSpace>(r);
  }
  ob::ScopedState<ob::SE2StateSpace> sa(space), sb(space);
  sa->setXY(a.x, a.y);
  sa->setYaw(a.yaw);
  sb->setXY(b.x, b.y);
  sb->setYaw(b.yaw);
  return curveIn(space, reverseAllowed(), r, a, sa.get(), sb.get(), params_.step);
}

namespace {
bool finitePose(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
}
}  // namespace

std::optional<Path> Planner::connect(const Pose2& a, const Pose2& b, bool* sampled) const {
  if (sampled) *sampled = false;
  // OMPL's curve functions assert on what they cannot solve (an abort, not an exception)
  if (!finitePose(a) || !finitePose(b)) return std::nullopt;
  if (collides(a) || collides(b)) return std::nullopt;
  Path direct = curve(a, b);
  if (!pathCollides(direct)) return direct;
  if (sampled) *sampled = true;
  return sample(a, b);
}

std::optional<Path> Planner::sample(const Pose2& a, const Pose2& b) const {
  const double r = tractor_.min_turning_radius;
  const bool rs = reverseAllowed();
  ob::StateSpacePtr space;
  if (rs) {
    space = std::make_shared<ob::ReedsSheppStateSpace>(r);
  } else {
    space = std::make_shared<ob::DubinsStateSpace>(r);
  }
  const auto& mb = map_.bounds();
  const double m = params_.bounds_margin;
  double x0 = std::min(a.x, b.x) - m, x1 = std::max(a.x, b.x) + m;
  double y0 = std::min(a.y, b.y) - m, y1 = std::max(a.y, b.y) + m;
  if (mb.valid) {
    x0 = std::max(x0, mb.min.x());
    y0 = std::max(y0, mb.min.y());
    x1 = std::min(x1, mb.max.x());
    y1 = std::min(y1, mb.max.y());
  }
  if (!(x1 > x0) || !(y1 > y0)) return std::nullopt;
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, x0);
  bounds.setHigh(0, x1);
  bounds.setLow(1, y0);
  bounds.setHigh(1, y1);
  space->as<ob::SE2StateSpace>()->setBounds(bounds);

  og::SimpleSetup ss(space);
  const auto si = ss.getSpaceInformation();
  ss.setStateValidityChecker([this, si](const ob::State* st) {
    if (!si->satisfiesBounds(st)) return false;
    const auto* se2 = st->as<ob::SE2StateSpace::StateType>();
    return !collides({se2->getX(), se2->getY(), se2->getYaw()});
  });
  if (rs) {
    si->setMotionValidator(std::make_shared<ob::ReedsSheppMotionValidator>(si));
  } else {
    si->setMotionValidator(std::make_shared<ob::DubinsMotionValidator>(si));
  }
  si->setStateValidityCheckingResolution(params_.check_step / space->getMaximumExtent());
  ob::ScopedState<ob::SE2StateSpace> sa(space), sb(space);
  sa->setXY(a.x, a.y);
  sa->setYaw(a.yaw);
  sb->setXY(b.x, b.y);
  sb->setYaw(b.yaw);
  ss.setStartAndGoalStates(sa, sb);
  // Dubins: RRT. Its distances are asymmetric, which RRT* and bidirectional planners do not
  // support (OMPL warns; rewiring assumes a metric, a goal tree would be driven backwards).
  // Reeds-Shepp curves are symmetric (a reversed curve is a curve): RRT-Connect, which joins
  // the exact goal far more reliably than RRT/RRT* that only sample it (measured: RRT* missed
  // it within 4000 iterations). Each run stops at its first exact solution; the solution is
  // simplified (shortcuts between vertices) and the best of `restarts` runs is kept (one
  // run's detours vary a lot).
  if (rs) {
    auto p = std::make_shared<og::RRTConnect>(si);
    p->setRange(3.0 * r);
    ss.setPlanner(p);
  } else {
    auto p = std::make_shared<og::RRT>(si);
    p->setRange(3.0 * r);
    p->setGoalBias(0.1);
    ss.setPlanner(p);
  }
  ss.setup();

  const auto t_start = std::chrono::steady_clock::now();
  std::optional<Path> best;
  for (unsigned run = 0; run < params_.restarts; ++run) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    const double remaining = time_limit_ - elapsed;
    if (remaining <= 0.0) break;
    if (run > 0) ss.clear();
    unsigned iterations = 0;
    const unsigned max_it = params_.max_iterations;
    const ob::PlannerTerminationCondition ptc = ob::plannerOrTerminationCondition(
        ob::timedPlannerTerminationCondition(remaining),
        ob::PlannerTerminationCondition([&iterations, max_it] { return ++iterations > max_it; }));
    const ob::PlannerStatus status = ss.solve(ptc);
    if (status != ob::PlannerStatus::EXACT_SOLUTION) continue;
    og::PathGeometric geo = ss.getSolutionPath();
    og::PathSimplifier simplifier(si);
    simplifier.simplifyMax(geo);
    Path out;
    const auto& states = geo.getStates();
    for (std::size_t i = 1; i < states.size(); ++i) {
      const auto* p = states[i - 1]->as<ob::SE2StateSpace::StateType>();
      out.append(curveIn(space, rs, r, {p->getX(), p->getY(), p->getYaw()}, states[i - 1],
                         states[i], params_.step));
    }
    if (out.empty() || pathCollides(out)) continue;
    if (!best || out.length() < best->length()) best = std::move(out);
  }
  return best;
}

Path Planner::lanePath(const Lane& lane, bool forward, double lead_in, double step) {
  const Pose2 e = laneEntry(lane, forward, lead_in);
  PathBuilder b(e, step);
  b.piece(lane.length() + 2.0 * lead_in, 0.0);
  return b.take();
}

std::optional<Path> Planner::headlandTurn(const Lane& from, bool from_forward, const Lane& to,
                                          bool to_forward, double lead_in, bool* sampled) const {
  if (sampled) *sampled = false;
  const Pose2 exit = laneExit(from, from_forward, lead_in);
  const Pose2 entry = laneEntry(to, to_forward, lead_in);
  const Point2 h(std::cos(exit.yaw), std::sin(exit.yaw));
  const Point2 he(std::cos(entry.yaw), std::sin(entry.yaw));
  const double two_r = 2.0 * tractor_.min_turning_radius;
  if (std::abs(from.direction().dot(to.direction())) > 0.9998 && h.dot(he) < 0.0) {
    // U-turn between parallel lanes: straight up to a common headland level past both lane
    // exits and past the ends (this side) of every row the turn crosses, then the curve.
    const Point2 n(-h.y(), h.x());
    const double ca = n.dot(exit.p()), cb = n.dot(entry.p());
    // A turn between lanes closer than 2R bulges up to 2R sideways (omega/bulb turn).
    const double margin = std::abs(ca - cb) < two_r - 1e-6 ? two_r + 1.0 : 0.0;
    const double lo = std::min(ca, cb) - margin, hi = std::max(ca, cb) + margin;
    double level = std::max(h.dot(exit.p()), h.dot(entry.p())) + params_.approach;
    for (const auto& row : map_.rows()) {
      if (std::abs(row.direction().dot(h)) < 0.9998) continue;
      const double cr = n.dot(row.start);
      if (cr <= lo + 0.1 || cr >= hi - 0.1) continue;
      level =
          std::max(level, std::max(h.dot(row.start), h.dot(row.end)) + lead_in + params_.approach);
    }
    const double ext_a = level - h.dot(exit.p()), ext_b = level - h.dot(entry.p());
    PathBuilder b(exit, params_.step);
    b.piece(ext_a, 0.0);
    const Pose2 a_high = b.pose();
    const Pose2 b_high{entry.x - ext_b * he.x(), entry.y - ext_b * he.y(), entry.yaw};
    Path path = b.take();
    Path mid = curve(a_high, b_high);
    path.append(mid);
    PathBuilder tail(b_high, params_.step);
    tail.piece(ext_b, 0.0);
    path.append(tail.path());
    if (!pathCollides(path)) return path;
  }
  return connect(exit, entry, sampled);
}

AvoidanceResult Planner::avoid(const Path& current, double s_now, const Pose2& pose,
                               bool thorough) const {
  AvoidanceResult res;
  if (current.empty() || !finitePose(pose) || !std::isfinite(s_now)) return res;
  const ScopedBudget budget(time_limit_,
                            thorough ? params_.mission_time_limit : params_.time_limit);
  const double s_end = current.length();
  s_now = std::clamp(s_now, 0.0, s_end);
  const double s_lo = std::min(s_now + params_.avoid_min_ahead, s_end);
  const double s_hi = std::min(s_now + (thorough ? 2.0 : 1.0) * params_.avoid_max_ahead, s_end);
  // Blocked stretch [b0, b1] of the path ahead, up to the farthest destination.
  double b0 = -1.0, b1 = -1.0;
  for (double s = s_now;; s += params_.check_step) {
    const double ss = std::min(s, s_hi);
    if (collides(current.at(ss).pose())) {
      if (b0 < 0.0) b0 = ss;
      b1 = ss;
    }
    if (ss >= s_hi) break;
  }
  auto piece = [&](double from, double to) {
    Path p;
    const std::size_t i0 = current.indexAt(from);
    p.points.push_back(current.at(from));
    for (std::size_t i = i0 + 1; i < current.points.size() && current.points[i].s < to; ++i) {
      p.points.push_back(current.points[i]);
    }
    p.points.push_back(current.at(to));
    const double s0 = p.points.front().s;
    for (auto& q : p.points) q.s -= s0;
    return p;
  };
  if (b0 < 0.0) {
    res.status = AvoidanceResult::Status::kDirect;
    res.goal_s = s_hi;
    res.path = piece(s_now, s_hi);
    return res;
  }
  double goal_s = std::clamp(b1 + params_.avoid_return, s_lo, s_hi);
  while (collides(current.at(goal_s).pose()) && goal_s < s_hi) {
    goal_s = std::min(goal_s + params_.check_step, s_hi);
  }
  res.goal_s = goal_s;
  const Pose2 goal = current.at(goal_s).pose();
  if (collides(goal) || collides(pose)) return res;
  // Via poses beside the middle of the blocked stretch, parallel to the path.
  const PathPoint mid = current.at(0.5 * (b0 + b1));
  const Point2 n(-std::sin(mid.yaw), std::cos(mid.yaw));
  std::optional<Path> best;
  for (double off : params_.via_offsets) {
    for (double side : {1.0, -1.0}) {
      const Point2 v = Point2(mid.x, mid.y) + side * off * n;
      const Pose2 via{v.x(), v.y(), mid.yaw};
      if (collides(via)) continue;
      Path p = curve(pose, via);
      p.append(curve(via, goal));
      if (best && p.length() >= best->length()) continue;
      if (!pathCollides(p)) best = std::move(p);
    }
  }
  if (best) {
    res.status = AvoidanceResult::Status::kAvoidance;
    res.path = std::move(*best);
    return res;
  }
  bool sampled = false;
  auto p = connect(pose, goal, &sampled);
  res.sampled = sampled;
  if (p) {
    res.status = AvoidanceResult::Status::kAvoidance;
    res.path = std::move(*p);
  }
  return res;
}

Path Planner::missionPath(const Mission& mission, std::vector<double>* task_start_s,
                          std::string* stop_reason) const {
  Path path;
  if (task_start_s) task_start_s->clear();
  if (stop_reason) stop_reason->clear();
  // Planned once at start, not in real time: the iteration cap decides (restored after).
  const ScopedBudget budget(time_limit_, params_.mission_time_limit);
  // Forward first; reversing (where allowed) only for what does not fit forward.
  auto forwardFirst = [this](const auto& plan) {
    forward_only_ = true;
    auto p = plan();
    forward_only_ = false;
    if (!p && !tractor_.trailer) p = plan();
    return p;
  };
  // A task that cannot be planned: an error, or the end of the plannable part.
  std::optional<std::string> failed;
  auto fail = [&](const std::string& why) {
    if (!stop_reason) throw std::runtime_error(why);
    failed = why;
  };
  const auto& lanes = map_.lanes();
  auto endPose = [&]() -> std::optional<Pose2> {
    if (path.empty()) return std::nullopt;
    return path.points.back().pose();
  };
  for (std::size_t i = 0; i < mission.tasks.size(); ++i) {
    const Task& t = mission.tasks[i];
    if (task_start_s) task_start_s->push_back(path.length());
    if (t.type == TaskType::kLane) {
      const Pose2 entry = laneEntry(lanes[t.lane], t.forward, mission.lead_in);
      const auto end = endPose();
      if (end && std::hypot(end->x - entry.x, end->y - entry.y) > 0.05) {
        // Previous task was a go-to: the transit to the lane entry ends it (the lane task
        // starts at the entry, so along-lane distances stay lead_in + rows).
        auto tr = forwardFirst([&] { return connect(*end, entry); });
        if (!tr) {
          fail("missionPath: no transit to " + t.name);
          break;
        }
        path.append(*tr);
        if (task_start_s) task_start_s->back() = path.length();
      }
      Path lane = lanePath(lanes[t.lane], t.forward, mission.lead_in, params_.step);
      if (pathLeavesGeofence(lane)) {  // its lead-in or lead-out beyond the working area
        fail("missionPath: " + t.name + " leaves the geofence (lead-in/out beyond the zones)");
        break;
      }
      path.append(lane);
    } else if (t.type == TaskType::kTurn) {
      const Task& a = mission.tasks.at(t.from_task);
      const Task& b = mission.tasks.at(t.to_task);
      if (a.type != TaskType::kLane || b.type != TaskType::kLane) {
        throw std::runtime_error("missionPath: " + t.name + " is not between two lanes");
      }
      auto turn = forwardFirst([&] {
        return headlandTurn(lanes[a.lane], a.forward, lanes[b.lane], b.forward, mission.lead_in);
      });
      if (!turn) {
        fail("missionPath: no collision-free " + t.name + " inside the geofence");
        break;
      }
      path.append(*turn);
    } else {
      const auto end = endPose();
      Pose2 goal = t.goal;
      if (!end) {
        PathBuilder b(goal, params_.step);
        path.append(b.path());
        continue;
      }
      if (!t.goal_has_heading) goal.yaw = std::atan2(goal.y - end->y, goal.x - end->x);
      auto tr = forwardFirst([&] { return connect(*end, goal); });
      if (!tr) {
        fail("missionPath: no collision-free route for " + t.name);
        break;
      }
      path.append(*tr);
    }
  }
  if (failed) {
    if (task_start_s) task_start_s->pop_back();  // the task that could not be planned
    *stop_reason = *failed;
  }
  return path;
}

std::optional<Point2> manoeuvreWhereForbidden(const Path& route, const Path& current, double s_from,
                                              double s_to,
                                              const std::function<bool(const Point2&)>& allowed,
                                              double tolerance) {
  if (current.empty()) return std::nullopt;
  const std::size_t a = current.indexAt(s_from), b = current.indexAt(s_to);
  for (const PathPoint& q : route.points) {
    const Point2 p(q.x, q.y);
    if (allowed(p)) continue;
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t k = a; k <= b && k < current.points.size(); ++k)
      d = std::min(d, std::hypot(current.points[k].x - q.x, current.points[k].y - q.y));
    if (d > tolerance) return p;
  }
  return std::nullopt;
}

}  // namespace orchard_mission
