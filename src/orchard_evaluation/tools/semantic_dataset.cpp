// Training / evaluation samples of the semantic observer from a simulated run, in-process and
// ROS-free: the simulator core (open loop, the scenario's route) feeds the DatasetBuilder of
// orchard_semantic exactly as the semantic nodelet is fed (one sample per laser scan, the
// latest stereo cloud if <= 0.3 s old, transformed from stereo_link to base_link with the
// simulator's mount), but with the TRUE pose and the TRUE label (/sim/ground_truth and
// /sim/semantic_label, due at the truth rate; the latest is used).
//
// usage: semantic_dataset --scenario FILE --out CSV [--seed N] [--duration S]
//                         [--repo-root DIR] [--quiet]
#include <unistd.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_map/orchard_map.hpp"
#include "orchard_semantic/dataset.hpp"
#include "orchard_sim/simulation.hpp"

namespace {
void usage() {
  std::cerr << "usage: semantic_dataset --scenario FILE --out CSV [--seed N] [--duration S]\n"
               "                        [--repo-root DIR] [--quiet]\n";
}

Eigen::Isometry3f mountTransform(const orchard_sim::Mount& m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(m.yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(m.pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(m.roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = m.xyz;
  return T.cast<float>();
}
}  // namespace

int main(int argc, char** argv) {
  std::string scenario_file, out, repo_root = ORCHARD_REPO_DIR;
  long seed = -1;
  double duration = -1.0;
  bool quiet = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--scenario") {
        scenario_file = next();
      } else if (a == "--out") {
        out = next();
      } else if (a == "--seed") {
        seed = std::stol(next());
      } else if (a == "--duration") {
        duration = std::stod(next());
      } else if (a == "--repo-root") {
        repo_root = next();
      } else if (a == "--quiet") {
        quiet = true;
      } else if (a == "-h" || a == "--help") {
        usage();
        return 0;
      } else {
        std::cerr << "semantic_dataset: unknown argument '" << a << "'\n";
        usage();
        return 2;
      }
    } catch (const std::exception& e) {
      std::cerr << "semantic_dataset: bad value for " << a << ": " << e.what() << "\n";
      return 2;
    }
  }
  if (scenario_file.empty() || out.empty()) {
    usage();
    return 2;
  }
  try {
    orchard_sim::Scenario scenario = orchard_sim::loadScenario(scenario_file, repo_root);
    if (seed >= 0) scenario.seed = static_cast<std::uint64_t>(seed);
    if (duration > 0.0) scenario.duration = duration;
    const auto map = std::make_shared<const orchard_map::OrchardMap>(
        orchard_map::OrchardMap::loadFile(scenario.map_file));
    const orchard_sim::SimulationParams params;
    orchard_sim::Simulation sim(scenario, map, params, /*open_loop=*/true);

    orchard_semantic::DatasetOptions options;
    const auto& lm = params.laser.mount;
    options.indicators.laser_mount = {lm.xyz.x(), lm.xyz.y(), lm.xyz.z(), lm.yaw};
    orchard_semantic::DatasetBuilder builder(options);
    const Eigen::Isometry3f stereo_to_base = mountTransform(params.stereo.mount);

    const bool tty = ::isatty(STDERR_FILENO) != 0;
    const auto wall0 = std::chrono::steady_clock::now();
    int last_pct = -1;
    const double total = scenario.duration;
    std::vector<Eigen::Vector3f> cloud;
    while (!sim.finished()) {
      const orchard_sim::SimOutputs& o = sim.step();
      if (o.truth) {
        const auto& s = sim.truth();
        builder.addPose(s.t, {s.x, s.y, s.yaw}, s.speed, s.yaw_rate);
        builder.addLabel(s.t, static_cast<int>(o.label));
      }
      if (o.stereo) {
        cloud.clear();
        cloud.reserve(o.stereo->points.size());
        for (const auto& p : o.stereo->points) cloud.push_back(stereo_to_base * p);
        builder.addCloud(o.stereo->stamp, cloud);
      }
      if (o.laser) {
        // As the ROS message carries them (float angles, range_min of the LMS-200 driver).
        orchard_semantic::PlanarScan scan;
        scan.ranges = o.laser->ranges;
        scan.angle_min = static_cast<float>(o.laser->angle_min);
        scan.angle_increment = static_cast<float>(o.laser->angle_increment);
        scan.range_min = 0.05f;
        scan.range_max = static_cast<float>(params.laser.max_range);
        builder.addScan(o.laser->stamp, scan);
      }
      const int pct = static_cast<int>(100.0 * sim.time() / total);
      if (!quiet && pct != last_pct && (tty || pct % 10 == 0)) {
        last_pct = pct;
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        std::fprintf(
            stderr,
            tty ? "\rsemantic_dataset: [%-40s] %3d%% %6.1f / %.0f s, %.1fx real time"
                : "semantic_dataset: [%-40s] %3d%% %6.1f / %.0f s, %.1fx real time\n",
            std::string(static_cast<std::size_t>(std::min(pct, 100) * 40 / 100), '#').c_str(), pct,
            sim.time(), total, wall > 0 ? sim.time() / wall : 0.0);
      }
    }
    if (!quiet && tty) std::fprintf(stderr, "\n");
    orchard_semantic::writeSamplesCsv(builder.samples(), out);
    const auto& st = builder.stats();
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    std::printf(
        "semantic_dataset: %zu samples (%zu unlabelled, %zu without a fresh cloud) from %.1f s "
        "simulated in %.1f s wall -> %s\n"
        "semantic_dataset: indicators %.2f ms per frame mean, %.2f ms max\n",
        st.samples, st.unlabelled, st.without_cloud, sim.time(), wall, out.c_str(),
        st.samples ? 1e3 * st.compute_seconds / static_cast<double>(st.samples) : 0.0,
        1e3 * st.compute_max_seconds);
  } catch (const std::exception& e) {
    std::cerr << "semantic_dataset: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
