// The simulator's outputs fed to orchard_semantic::DatasetBuilder exactly as the semantic
// nodelet is fed (semantic_dataset, semantic_map_check): the stereo cloud transformed from
// stereo_link to base_link with the simulator's mount, the scan as the ROS message carries it
// (float angles, the LMS-200 driver's range_min), the laser mount from the simulator's. The
// pose and labels are the caller's (true pose, or another).
#pragma once

#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "orchard_semantic/dataset.hpp"
#include "orchard_sim/simulation.hpp"

namespace orchard_evaluation {

/// The command line of a tool over one simulated run: --scenario FILE, --seed N, --duration S,
/// --repo-root DIR, --quiet, -h, and the tool's own options through `own` (true: taken).
struct SimRunArgs {
  std::string scenario, repo_root = ORCHARD_REPO_DIR;
  long seed = -1;
  double duration = -1.0;
  bool quiet = false;

  /// 0: parsed; 1: help printed (exit 0); 2: an error, printed (exit 2).
  int parse(
      int argc, char** argv, const char* tool, const std::function<void()>& usage,
      const std::function<bool(const std::string&, const std::function<std::string()>&)>& own) {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const std::function<std::string()> next = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      try {
        if (a == "--scenario") {
          scenario = next();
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
          return 1;
        } else if (!own(a, next)) {
          std::cerr << tool << ": unknown argument '" << a << "'\n";
          usage();
          return 2;
        }
      } catch (const std::exception& e) {
        std::cerr << tool << ": bad value for " << a << ": " << e.what() << "\n";
        return 2;
      }
    }
    return 0;
  }

  /// The scenario with --seed and --duration applied.
  orchard_sim::Scenario load() const {
    orchard_sim::Scenario s = orchard_sim::loadScenario(scenario, repo_root);
    if (seed >= 0) s.seed = static_cast<std::uint64_t>(seed);
    if (duration > 0.0) s.duration = duration;
    return s;
  }
};

inline Eigen::Isometry3f mountTransform(const orchard_sim::Mount& m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(m.yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(m.pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(m.roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = m.xyz;
  return T.cast<float>();
}

/// A progress bar of a simulated run on stderr: redrawn in place on a terminal, a line every
/// 10 % otherwise; silent when quiet.
class SimProgress {
 public:
  SimProgress(const char* tool, double total, bool quiet)
      : tool_(tool),
        total_(total),
        quiet_(quiet),
        tty_(::isatty(STDERR_FILENO) != 0),
        wall0_(std::chrono::steady_clock::now()) {}
  /// s of wall time since the start.
  double wall() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  }
  void update(double sim_time) {
    const int pct = static_cast<int>(100.0 * sim_time / total_);
    if (quiet_ || pct == last_pct_ || !(tty_ || pct % 10 == 0)) return;
    last_pct_ = pct;
    const double w = wall();
    std::fprintf(stderr,
                 tty_ ? "\r%s: [%-40s] %3d%% %6.1f / %.0f s, %.1fx real time"
                      : "%s: [%-40s] %3d%% %6.1f / %.0f s, %.1fx real time\n",
                 tool_,
                 std::string(static_cast<std::size_t>(std::min(pct, 100) * 40 / 100), '#').c_str(),
                 pct, sim_time, total_, w > 0 ? sim_time / w : 0.0);
  }
  /// Ends the bar's line on a terminal.
  void done() const {
    if (!quiet_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  const char* tool_;
  double total_;
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point wall0_;
  int last_pct_ = -1;
};

/// Dataset options with the simulator's laser mount.
inline orchard_semantic::DatasetOptions datasetOptions(const orchard_sim::SimulationParams& p) {
  orchard_semantic::DatasetOptions o;
  const auto& lm = p.laser.mount;
  o.indicators.laser_mount = {lm.xyz.x(), lm.xyz.y(), lm.xyz.z(), lm.yaw};
  return o;
}

/// Feeds one simulation step's stereo cloud and laser scan (the caller adds poses and labels
/// before); returns the sample of the scan, if one was made.
class SemanticFeed {
 public:
  explicit SemanticFeed(const orchard_sim::SimulationParams& p)
      : stereo_to_base_(mountTransform(p.stereo.mount)), range_max_(p.laser.max_range) {}

  std::optional<orchard_semantic::Sample> feed(const orchard_sim::SimOutputs& o,
                                               orchard_semantic::DatasetBuilder& builder) {
    if (o.stereo) {
      cloud_.clear();
      cloud_.reserve(o.stereo->points.size());
      for (const auto& p : o.stereo->points) cloud_.push_back(stereo_to_base_ * p);
      builder.addCloud(o.stereo->stamp, cloud_);
    }
    if (!o.laser) return std::nullopt;
    orchard_semantic::PlanarScan scan;
    scan.ranges = o.laser->ranges;
    scan.angle_min = static_cast<float>(o.laser->angle_min);
    scan.angle_increment = static_cast<float>(o.laser->angle_increment);
    scan.range_min = 0.05f;
    scan.range_max = static_cast<float>(range_max_);
    return builder.addScan(o.laser->stamp, scan);
  }

 private:
  Eigen::Isometry3f stereo_to_base_;
  double range_max_;
  std::vector<Eigen::Vector3f> cloud_;
};

}  // namespace orchard_evaluation
