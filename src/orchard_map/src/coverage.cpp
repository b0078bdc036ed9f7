// Coverage order of the lanes (see coverage.hpp).
#include "orchard_map/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace orchard_map {

namespace {

constexpr std::size_t kMaxBlock = 12;
constexpr double kParallelCos = 0.9998;  // ~1 deg
constexpr double kOmegaPenalty = 1e4;    // m-equivalent cost of joining lanes closer than 2R

bool parallel(const Lane& a, const Lane& b) {
  return std::abs(a.direction().dot(b.direction())) > kParallelCos;
}

double lateral(const Lane& l, const Point2& u) { return Point2(-u.y(), u.x()).dot(l.start); }

std::vector<std::vector<std::size_t>> makeBlocks(const OrchardMap& map) {
  const auto& lanes = map.lanes();
  std::vector<std::vector<std::size_t>> blocks;
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    bool join = false;
    if (!blocks.empty() && blocks.back().back() + 1 == i) {
      const Lane& prev = lanes[i - 1];
      const Lane& cur = lanes[i];
      const Point2 u = prev.direction();
      join = parallel(prev, cur) && prev.right_row == cur.left_row &&
             std::abs(u.dot(prev.start) - u.dot(cur.start)) < 1.0 &&
             std::abs(u.dot(prev.end) - u.dot(cur.end)) < 1.0;
    }
    if (join) {
      blocks.back().push_back(i);
    } else {
      blocks.push_back({i});
    }
  }
  std::vector<std::vector<std::size_t>> out;
  for (const auto& b : blocks) {
    const std::size_t chunks = (b.size() + kMaxBlock - 1) / kMaxBlock;
    std::size_t begin = 0;
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::size_t end = (b.size() * (c + 1)) / chunks;
      out.emplace_back(b.begin() + static_cast<long>(begin), b.begin() + static_cast<long>(end));
      begin = end;
    }
  }
  return out;
}

// Held-Karp: order of n lanes minimising start_cost[first] + sum edge[i][j].
std::vector<std::size_t> bestOrder(const std::vector<double>& start_cost,
                                   const std::vector<std::vector<double>>& edge) {
  const std::size_t n = start_cost.size();
  const std::size_t full = (std::size_t{1} << n) - 1;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> dp(full + 1, std::vector<double>(n, kInf));
  std::vector<std::vector<int>> from(full + 1, std::vector<int>(n, -1));
  for (std::size_t i = 0; i < n; ++i) dp[std::size_t{1} << i][i] = start_cost[i];
  for (std::size_t mask = 1; mask <= full; ++mask) {
    for (std::size_t j = 0; j < n; ++j) {
      if (!(mask & (std::size_t{1} << j)) || dp[mask][j] == kInf) continue;
      for (std::size_t k = 0; k < n; ++k) {
        if (mask & (std::size_t{1} << k)) continue;
        const std::size_t next = mask | (std::size_t{1} << k);
        const double c = dp[mask][j] + edge[j][k];
        if (c < dp[next][k]) {
          dp[next][k] = c;
          from[next][k] = static_cast<int>(j);
        }
      }
    }
  }
  std::size_t last = 0;
  for (std::size_t j = 1; j < n; ++j) {
    if (dp[full][j] < dp[full][last]) last = j;
  }
  std::vector<std::size_t> order;
  std::size_t mask = full;
  int cur = static_cast<int>(last);
  while (cur >= 0) {
    order.push_back(static_cast<std::size_t>(cur));
    const int prev = from[mask][static_cast<std::size_t>(cur)];
    mask &= ~(std::size_t{1} << static_cast<std::size_t>(cur));
    cur = prev;
  }
  std::reverse(order.begin(), order.end());
  return order;
}

}  // namespace

std::vector<LaneDrive> coverageOrder(const OrchardMap& map, double turning_radius) {
  if (!(turning_radius > 0.0)) throw std::invalid_argument("coverageOrder: turning_radius <= 0");
  std::vector<LaneDrive> drives;
  const auto& lanes = map.lanes();
  if (lanes.empty()) return drives;
  const double two_r = 2.0 * turning_radius;
  auto blocks = makeBlocks(map);
  auto west = [&](const std::vector<std::size_t>& b) {
    double x = std::numeric_limits<double>::infinity();
    for (std::size_t i : b) x = std::min(x, 0.5 * (lanes[i].start.x() + lanes[i].end.x()));
    return x;
  };
  std::stable_sort(blocks.begin(), blocks.end(),
                   [&](const auto& a, const auto& b) { return west(a) < west(b); });
  for (const auto& block : blocks) {
    const std::size_t n = block.size();
    const Point2 u = lanes[block.front()].direction();
    std::vector<double> c(n);
    for (std::size_t i = 0; i < n; ++i) c[i] = lateral(lanes[block[i]], u);
    auto cost = [&](double dc) {
      return std::abs(dc) + (std::abs(dc) < two_r - 1e-6 ? kOmegaPenalty : 0.0);
    };
    std::vector<double> start_cost(n, 0.0);
    if (drives.empty()) {
      std::size_t first = 0;
      for (std::size_t i = 1; i < n; ++i) {
        const Lane& a = lanes[block[i]];
        const Lane& b = lanes[block[first]];
        if (a.start.x() + a.end.x() < b.start.x() + b.end.x()) first = i;
      }
      std::fill(start_cost.begin(), start_cost.end(), std::numeric_limits<double>::infinity());
      start_cost[first] = 0.0;
    } else {
      const Lane& prev = lanes[drives.back().lane];
      const Point2 exit = drives.back().forward ? prev.end : prev.start;
      for (std::size_t i = 0; i < n; ++i) {
        const Lane& l = lanes[block[i]];
        start_cost[i] = parallel(prev, l) ? cost(c[i] - lateral(prev, u))
                                          : (exit - 0.5 * (l.start + l.end)).norm();
      }
    }
    std::vector<std::vector<double>> edge(n, std::vector<double>(n, 0.0));
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) edge[i][j] = cost(c[i] - c[j]);
    }
    const auto order = bestOrder(start_cost, edge);
    for (std::size_t k = 0; k < n; ++k) {
      const Lane& l = lanes[block[order[k]]];
      bool forward;
      if (drives.empty()) {
        forward = l.start.y() <= l.end.y();  // from the south end
      } else {
        const Lane& prev = lanes[drives.back().lane];
        const Point2 exit = drives.back().forward ? prev.end : prev.start;
        const Point2 out = drives.back().forward ? prev.direction() : Point2(-prev.direction());
        forward = parallel(prev, l) ? out.dot(l.direction()) < 0.0
                                    : (exit - l.start).norm() <= (exit - l.end).norm();
      }
      drives.push_back({block[order[k]], forward});
    }
  }
  return drives;
}

}  // namespace orchard_map
