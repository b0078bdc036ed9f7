// Moving obstacles: clustering, tracking, constant-velocity prediction against the path.
#include "orchard_mission/moving_obstacles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace orchard_mission {

namespace {
void require(bool ok, const char* field, double v, const char* what) {
  if (!ok) {
    throw std::invalid_argument(std::string("MovingObstacleParams.") + field + " = " +
                                std::to_string(v) + ": " + what);
  }
}
bool pos(double v) { return std::isfinite(v) && v > 0.0; }

// Connected components of the cells under the link distance (union-find over the pairs; the
// unmapped cells are few: people, crates).
std::vector<std::vector<std::size_t>> clusters(const std::vector<Point2>& cells, double link) {
  const std::size_t n = cells.size();
  std::vector<std::size_t> parent(n);
  for (std::size_t i = 0; i < n; ++i) parent[i] = i;
  auto find = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  const double l2 = link * link;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      if ((cells[i] - cells[j]).squaredNorm() <= l2) parent[find(i)] = find(j);
  std::vector<std::vector<std::size_t>> out;
  std::vector<long> index(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t r = find(i);
    if (index[r] < 0) {
      index[r] = static_cast<long>(out.size());
      out.emplace_back();
    }
    out[static_cast<std::size_t>(index[r])].push_back(i);
  }
  return out;
}

// Least-squares velocity of the centroid history (zero with fewer than 2 distinct times).
Point2 fitVelocity(const std::deque<std::pair<double, Point2>>& h) {
  if (h.size() < 2) return {0.0, 0.0};
  double tm = 0.0;
  Point2 pm(0.0, 0.0);
  for (const auto& e : h) {
    tm += e.first;
    pm += e.second;
  }
  tm /= static_cast<double>(h.size());
  pm /= static_cast<double>(h.size());
  double stt = 0.0;
  Point2 stp(0.0, 0.0);
  for (const auto& e : h) {
    stt += (e.first - tm) * (e.first - tm);
    stp += (e.first - tm) * (e.second - pm);
  }
  return stt > 1e-9 ? Point2(stp / stt) : Point2(0.0, 0.0);
}

// Distance from q to the footprint rectangle at `pose` (0 inside).
double footprintDistance(const Pose2& pose, const Footprint& f, const Point2& q) {
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const double dx = q.x() - pose.x, dy = q.y() - pose.y;
  const double lx = c * dx + s * dy, ly = -s * dx + c * dy;
  const double ex = std::max({-f.rear - lx, lx - f.front, 0.0});
  const double ey = std::max(std::abs(ly) - f.half_width, 0.0);
  return std::hypot(ex, ey);
}
}  // namespace

void MovingObstacleParams::validate() const {
  require(pos(link), "link", link, "must be finite and > 0");
  require(pos(gate), "gate", gate, "must be finite and > 0");
  require(pos(window), "window", window, "must be finite and > 0");
  require(pos(max_age), "max_age", max_age, "must be finite and > 0");
  require(pos(max_age_moving), "max_age_moving", max_age_moving, "must be finite and > 0");
  require(pos(min_speed), "min_speed", min_speed, "must be finite and > 0");
  require(std::isfinite(min_track_age) && min_track_age >= 0.0, "min_track_age", min_track_age,
          "must be finite and >= 0");
  require(pos(max_speed) && max_speed > min_speed, "max_speed", max_speed,
          "must be finite and > min_speed");
  require(pos(max_extent), "max_extent", max_extent, "must be finite and > 0");
  require(pos(horizon), "horizon", horizon, "must be finite and > 0");
  require(pos(step) && horizon / step <= 1000.0, "step", step,
          "must be finite, > 0 and >= horizon / 1000");
  require(std::isfinite(margin) && margin >= 0.0, "margin", margin, "must be finite and >= 0");
  require(std::isfinite(prefer_moving_by) && prefer_moving_by >= 0.0, "prefer_moving_by",
          prefer_moving_by, "must be finite and >= 0");
  require(max_cells >= 1, "max_cells", static_cast<double>(max_cells), "must be >= 1");
}

double sensingSpeedLimit(double range_ahead, double deceleration, double reaction,
                         double walker_speed, double margin) {
  if (!pos(range_ahead) || !pos(deceleration) || !(std::isfinite(reaction) && reaction >= 0.0) ||
      !(std::isfinite(walker_speed) && walker_speed >= 0.0) ||
      !(std::isfinite(margin) && margin >= 0.0)) {
    throw std::invalid_argument(
        "sensingSpeedLimit: range_ahead " + std::to_string(range_ahead) + ", deceleration " +
        std::to_string(deceleration) + ", reaction " + std::to_string(reaction) +
        ", walker_speed " + std::to_string(walker_speed) + ", margin " + std::to_string(margin) +
        ": range and deceleration must be > 0, the others >= 0");
  }
  const double a = 1.0 / (2.0 * deceleration);
  const double b = reaction + walker_speed / deceleration;
  const double c = walker_speed * reaction + margin - range_ahead;
  if (c >= 0.0) return 0.0;
  return (-b + std::sqrt(b * b - 4.0 * a * c)) / (2.0 * a);
}

MovingObstacles::MovingObstacles(MovingObstacleParams p) : p_(p) { p_.validate(); }

std::size_t MovingObstacles::movingCount() const {
  return static_cast<std::size_t>(
      std::count_if(tracks_.begin(), tracks_.end(), [](const MovingTrack& t) { return t.moving; }));
}

void MovingObstacles::update(double stamp, const std::vector<Point2>& cells) {
  if (!std::isfinite(stamp)) return;
  if (stamp < last_stamp_) tracks_.clear();
  last_stamp_ = stamp;
  // clusters -> centroid, extent, cells relative to the centroid
  struct Blob {
    Point2 centroid;
    double extent;
    std::vector<Point2> rel;
  };
  std::vector<Blob> blobs;
  for (const auto& members : clusters(cells, p_.link)) {
    Blob b{Point2(0.0, 0.0), 0.0, {}};
    for (std::size_t i : members) b.centroid += cells[i];
    b.centroid /= static_cast<double>(members.size());
    const std::size_t stride =
        std::max<std::size_t>(1, (members.size() + p_.max_cells - 1) / p_.max_cells);
    for (std::size_t k = 0; k < members.size(); ++k) {
      const Point2 r = cells[members[k]] - b.centroid;
      b.extent = std::max(b.extent, r.norm());
      if (k % stride == 0 && b.rel.size() < p_.max_cells) b.rel.push_back(r);
    }
    blobs.push_back(std::move(b));
  }
  // greedy nearest-neighbour association against each track's predicted centroid
  std::vector<bool> used(blobs.size(), false);
  std::vector<std::pair<double, std::pair<std::size_t, std::size_t>>> pairs;
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    const MovingTrack& tr = tracks_[t];
    const Point2 pred = tr.centroid + tr.velocity * (stamp - tr.last_seen);
    for (std::size_t b = 0; b < blobs.size(); ++b) {
      // against the prediction or the last position (a jittery velocity must not lose a track)
      const double d =
          std::min((blobs[b].centroid - pred).norm(), (blobs[b].centroid - tr.centroid).norm());
      if (d <= p_.gate) pairs.push_back({d, {t, b}});
    }
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<bool> track_done(tracks_.size(), false);
  for (const auto& pr : pairs) {
    const std::size_t t = pr.second.first, b = pr.second.second;
    if (track_done[t] || used[b]) continue;
    track_done[t] = used[b] = true;
    MovingTrack& tr = tracks_[t];
    tr.centroid = blobs[b].centroid;
    tr.extent = blobs[b].extent;
    tr.cells = blobs[b].rel;
    tr.last_seen = stamp;
    tr.history.emplace_back(stamp, tr.centroid);
    while (!tr.history.empty() && stamp - tr.history.front().first > p_.window)
      tr.history.pop_front();
    tr.velocity = fitVelocity(tr.history);
    const double v = tr.velocity.norm();
    tr.moving = stamp - tr.first_seen >= p_.min_track_age && v >= p_.min_speed &&
                v <= p_.max_speed && tr.extent <= p_.max_extent;
  }
  // drop stale tracks, start new ones
  tracks_.erase(std::remove_if(tracks_.begin(), tracks_.end(),
                               [&](const MovingTrack& t) {
                                 return stamp - t.last_seen >
                                        (t.moving ? p_.max_age_moving : p_.max_age);
                               }),
                tracks_.end());
  for (std::size_t b = 0; b < blobs.size(); ++b) {
    if (used[b]) continue;
    MovingTrack tr;
    tr.id = next_id_++;
    tr.centroid = blobs[b].centroid;
    tr.extent = blobs[b].extent;
    tr.cells = blobs[b].rel;
    tr.first_seen = tr.last_seen = stamp;
    tr.history.emplace_back(stamp, tr.centroid);
    tracks_.push_back(std::move(tr));
  }
}

std::optional<std::pair<double, int>> MovingObstacles::firstConflict(const Path& path, double s_now,
                                                                     double speed,
                                                                     const Footprint& footprint,
                                                                     double stamp) const {
  if (path.empty()) return std::nullopt;
  speed = std::max(0.0, speed);
  const int steps = static_cast<int>(std::ceil(p_.horizon / p_.step));
  for (int k = 0; k <= steps; ++k) {
    const double tau = k * p_.step;
    const Pose2 pose = path.at(std::min(s_now + speed * tau, path.length())).pose();
    for (const MovingTrack& tr : tracks_) {
      if (!tr.moving) continue;
      const Point2 c = tr.centroid + tr.velocity * (stamp - tr.last_seen + tau);
      // cheap reject: the cluster's bounding circle far from the footprint
      if (footprintDistance(pose, footprint, c) > tr.extent + p_.margin) continue;
      for (const Point2& r : tr.cells)
        if (footprintDistance(pose, footprint, c + r) <= p_.margin) return {{tau, tr.id}};
    }
  }
  return std::nullopt;
}

YieldDecision MovingObstacles::decide(const Path& path, double s_now, double speed,
                                      const Footprint& footprint, double stamp) const {
  YieldDecision d;
  const auto go = firstConflict(path, s_now, speed, footprint, stamp);
  const auto stand = firstConflict(path, s_now, 0.0, footprint, stamp);
  d.conflict_moving = go.has_value();
  d.conflict_standing = stand.has_value();
  if (go) {
    d.time = go->first;
    d.track = go->second;
  }
  // Continuing conflicts and standing does not: yield. Both conflict (the mover would walk into
  // a standing tractor too): whichever meets it later; a tie goes to standing (a stopped
  // tractor is what a person can see and walk around).
  if (!go) {
    d.yield = Yield::kNone;
  } else if (!stand) {
    d.yield = Yield::kHalt;
  } else {
    d.yield = go->first > stand->first + p_.prefer_moving_by ? Yield::kNone : Yield::kHalt;
  }
  return d;
}

}  // namespace orchard_mission
