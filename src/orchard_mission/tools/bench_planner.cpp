// Planning-time benchmark of the mission planner (issue 7, target <= 50 ms per headland turn),
// ROS-free, with the planner parameters the Mission nodelet uses (PlannerParams defaults):
//  1. every headland turn of the default mission on the map, with a trailer (Dubins, forward
//     only) and without (Reeds-Shepp): the direct curves;
//  2. the same turns with an obstacle (DiscObstacles) placed on the direct curve (at a random
//     point of its middle half): the sampled routes (or none);
//  3. avoidance requests (Planner::avoid) with a person-sized obstacle on a headland path
//     (the direct turn paths), the tractor 6-10 m before it.
// Prints `key value` lines (scripts/lib/benchmark.py parses them):
//   <part>_n, <part>_mean_ms, <part>_p95_ms, <part>_max_ms, plus outcome counts.
// Usage: bench_planner --map maps/default_orchard.yaml [--samples N] [--seed S]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <random>
#include <string>
#include <vector>

#include "orchard_mission/mission.hpp"
#include "orchard_mission/planner.hpp"

namespace om = orchard_mission;
using orchard_map::OrchardMap;

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void printStats(const std::string& key, std::vector<double> ms) {
  std::printf("%s_n %zu\n", key.c_str(), ms.size());
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  double sum = 0.0;
  for (double v : ms) sum += v;
  // p95: nearest rank.
  const std::size_t k =
      std::min(ms.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * ms.size())) - 1);
  std::printf("%s_mean_ms %.3f\n%s_p95_ms %.3f\n%s_max_ms %.3f\n", key.c_str(), sum / ms.size(),
              key.c_str(), ms[k], key.c_str(), ms.back());
}

struct Turn {
  const orchard_map::Lane* from;
  bool from_forward;
  const orchard_map::Lane* to;
  bool to_forward;
};

}  // namespace

int main(int argc, char** argv) {
  std::string map_path;
  int samples = 3;  // obstacle placements per turn (parts 2 and 3)
  unsigned seed = 7;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--map" && i + 1 < argc) {
      map_path = argv[++i];
    } else if (a == "--samples" && i + 1 < argc) {
      samples = std::atoi(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = static_cast<unsigned>(std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: %s --map FILE [--samples N] [--seed S]\n", argv[0]);
      return 2;
    }
  }
  if (map_path.empty() || samples < 1) {
    std::fprintf(stderr, "usage: %s --map FILE [--samples N >= 1] [--seed S]\n", argv[0]);
    return 2;
  }
  try {
    const OrchardMap map = OrchardMap::loadFile(map_path);
    std::mt19937 rng(seed);
    for (bool trailer : {true, false}) {
      const std::string tag = trailer ? "trailer" : "notrailer";
      om::TractorSpec spec;
      spec.trailer = trailer;
      om::Planner planner(map, spec);
      const om::Mission mission = om::defaultMission(map, spec);
      std::vector<Turn> turns;
      for (const auto& task : mission.tasks) {
        if (task.type != om::TaskType::kTurn) continue;
        const auto& a = mission.tasks[task.from_task];
        const auto& b = mission.tasks[task.to_task];
        turns.push_back({&map.lanes()[a.lane], a.forward, &map.lanes()[b.lane], b.forward});
      }
      // 1. Direct turns.
      std::vector<double> direct_ms;
      std::vector<om::Path> direct_paths;
      int direct_sampled = 0, direct_none = 0;
      for (const auto& t : turns) {
        bool sampled = false;
        const auto t0 = Clock::now();
        const auto path = planner.headlandTurn(*t.from, t.from_forward, *t.to, t.to_forward,
                                               mission.lead_in, &sampled);
        direct_ms.push_back(msSince(t0));
        if (!path) {
          ++direct_none;
          continue;
        }
        if (sampled) ++direct_sampled;
        direct_paths.push_back(*path);
      }
      printStats("turn_direct_" + tag, direct_ms);
      std::printf("turn_direct_%s_sampled %d\nturn_direct_%s_none %d\n", tag.c_str(),
                  direct_sampled, tag.c_str(), direct_none);

      // 2. Turns with an obstacle on the direct curve (1.0 m radius: a parked implement or a
      // group of people; a point in the middle half of the turn, where it is in the headland).
      std::vector<double> obst_ms;
      int obst_sampled = 0, obst_none = 0, obst_colliding = 0;
      std::uniform_real_distribution<double> frac(0.25, 0.75);
      for (std::size_t i = 0; i < turns.size() && i < direct_paths.size(); ++i) {
        const auto& t = turns[i];
        for (int k = 0; k < samples; ++k) {
          const auto p = direct_paths[i].at(frac(rng) * direct_paths[i].length());
          om::DiscObstacles obs({{{p.x, p.y}, 1.0}});
          planner.setObstacles(&obs);
          bool sampled = false;
          const auto t0 = Clock::now();
          const auto path = planner.headlandTurn(*t.from, t.from_forward, *t.to, t.to_forward,
                                                 mission.lead_in, &sampled);
          obst_ms.push_back(msSince(t0));
          if (!path) {
            ++obst_none;
          } else {
            if (sampled) ++obst_sampled;
            if (planner.pathCollides(*path)) ++obst_colliding;
          }
          planner.setObstacles(nullptr);
        }
      }
      printStats("turn_obstacle_" + tag, obst_ms);
      std::printf("turn_obstacle_%s_sampled %d\nturn_obstacle_%s_none %d\n", tag.c_str(),
                  obst_sampled, tag.c_str(), obst_none);
      std::printf("turn_obstacle_%s_colliding %d\n", tag.c_str(), obst_colliding);

      // 3. Avoidance: a person (0.4 m disc: 0.3 m body + margin) on a headland path (the
      // direct turns), the tractor 6-10 m before its front touches it.
      std::vector<double> avoid_ms;
      int n_direct = 0, n_avoid = 0, n_none = 0, n_sampled = 0, n_colliding = 0;
      std::uniform_real_distribution<double> before(6.0, 10.0);
      for (const auto& path : direct_paths) {
        for (int k = 0; k < samples; ++k) {
          const double s_obs = frac(rng) * path.length();
          const double s_now = std::max(0.0, s_obs - 2.8 - before(rng));
          const auto p = path.at(s_obs);
          om::DiscObstacles obs({{{p.x, p.y}, 0.4}});
          planner.setObstacles(&obs);
          const auto t0 = Clock::now();
          const auto res = planner.avoid(path, s_now, path.at(s_now).pose());
          avoid_ms.push_back(msSince(t0));
          switch (res.status) {
            case om::AvoidanceResult::Status::kDirect:
              ++n_direct;
              break;
            case om::AvoidanceResult::Status::kAvoidance:
              ++n_avoid;
              break;
            case om::AvoidanceResult::Status::kNone:
              ++n_none;
              break;
          }
          if (res.sampled) ++n_sampled;
          if (res.status == om::AvoidanceResult::Status::kAvoidance &&
              planner.pathCollides(res.path))
            ++n_colliding;
          planner.setObstacles(nullptr);
        }
      }
      printStats("avoid_" + tag, avoid_ms);
      std::printf("avoid_%s_direct %d\navoid_%s_avoidance %d\navoid_%s_none %d\n", tag.c_str(),
                  n_direct, tag.c_str(), n_avoid, tag.c_str(), n_none);
      std::printf("avoid_%s_sampled %d\navoid_%s_colliding %d\n", tag.c_str(), n_sampled,
                  tag.c_str(), n_colliding);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_planner: %s\n", e.what());
    return 1;
  }
  return 0;
}
