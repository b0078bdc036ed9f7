// Training / evaluation samples of the semantic observer from a simulated run, in-process and
// ROS-free: the simulator core (open loop, the scenario's route) feeds the DatasetBuilder of
// orchard_semantic exactly as the semantic nodelet is fed (one sample per laser scan, the
// latest stereo cloud if <= 0.3 s old, transformed from stereo_link to base_link with the
// simulator's mount), but with the TRUE pose and the TRUE label (/sim/ground_truth and
// /sim/semantic_label, due at the truth rate; the latest is used).
//
// usage: semantic_dataset --scenario FILE --out CSV [--seed N] [--duration S]
//                         [--repo-root DIR] [--quiet]

#include <Eigen/Geometry>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_map/orchard_map.hpp"
#include "orchard_semantic/dataset.hpp"
#include "orchard_sim/simulation.hpp"
#include "semantic_feed.hpp"

namespace {
void usage() {
  std::cerr << "usage: semantic_dataset --scenario FILE --out CSV [--seed N] [--duration S]\n"
               "                        [--repo-root DIR] [--quiet]\n";
}

}  // namespace

int main(int argc, char** argv) {
  orchard_evaluation::SimRunArgs args;
  std::string out;
  const int parsed =
      args.parse(argc, argv, "semantic_dataset", usage,
                 [&](const std::string& a, const std::function<std::string()>& next) {
                   if (a != "--out") return false;
                   out = next();
                   return true;
                 });
  if (parsed != 0) return parsed == 1 ? 0 : 2;
  if (args.scenario.empty() || out.empty()) {
    usage();
    return 2;
  }
  const bool quiet = args.quiet;
  try {
    orchard_sim::Scenario scenario = args.load();
    const auto map = std::make_shared<const orchard_map::OrchardMap>(
        orchard_map::OrchardMap::loadFile(scenario.map_file));
    const orchard_sim::SimulationParams params;
    orchard_sim::Simulation sim(scenario, map, params, /*open_loop=*/true);

    orchard_semantic::DatasetBuilder builder(orchard_evaluation::datasetOptions(params));
    orchard_evaluation::SemanticFeed feed(params);

    orchard_evaluation::SimProgress progress("semantic_dataset", scenario.duration, quiet);
    while (!sim.finished()) {
      const orchard_sim::SimOutputs& o = sim.step();
      if (o.truth) {
        const auto& s = sim.truth();
        builder.addPose(s.t, {s.x, s.y, s.yaw}, s.speed, s.yaw_rate);
        builder.addLabel(s.t, static_cast<int>(o.label));
      }
      feed.feed(o, builder);
      progress.update(sim.time());
    }
    progress.done();
    orchard_semantic::writeSamplesCsv(builder.samples(), out);
    const auto& st = builder.stats();
    const double wall = progress.wall();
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
