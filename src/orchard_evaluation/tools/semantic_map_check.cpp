// The semantic supervision against a WRONG a-priori map, in-process and ROS-free: the
// simulator builds the scenario's world (its `map:`) and drives, open loop, the default route
// of the a-priori map (--map; the stack's belief), or of the world with --route world (rows
// the map lacks are driven only so); every laser scan is turned into a frame
// exactly as the semantic nodelet does (DatasetBuilder: map-free indicators, the latest stereo
// cloud), quantised by the model and fed to the observer, and the semantic supervisor compares
// the observer's state with the a-priori map's label at the pose. The pose is the true one
// (the localisation's is centimetres off in these runs; the map error is what is staged).
//
// Frames are classed by the truth: CHANGED where the world's label at the pose is
// incompatible with the a-priori map's (the supervisor's own table), TOLERATED where they
// differ but are compatible (e.g. a dense block that is now sparse), AGREED elsewhere.
// Reported (JSON and text):
//  - flagged: inconsistent frames among the changed ones from `settle` s (default 2 s, the
//    issue's) after entering the changed area (a run of changed frames);
//  - follows_world: the observer's state equals the world's label, in changed and tolerated
//    frames; follows_world_compatible: it is compatible with the world's label (the table's
//    pairs, e.g. headland seen on open ground);
//  - consistent_where_right: consistent frames among the agreed ones, except those within the
//    supervisor's recovery_hold after the last changed frame (it is meant to stay inconsistent
//    then; those frames are counted as `recovering`);
//  - accuracy of the observer and of "map says" (state = the a-priori map's label at the pose)
//    against the world, over all frames.
//
// usage: semantic_map_check --scenario FILE [--map APRIORI] [--model FILE] [--supervisor FILE]
//                           [--seed N] [--duration S] [--settle S] [--route map|world]
//                           [--json OUT] [--quiet] [--repo-root DIR]

#include <Eigen/Geometry>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "orchard_map/orchard_map.hpp"
#include "orchard_semantic/automaton.hpp"
#include "orchard_semantic/dataset.hpp"
#include "orchard_semantic/semantic_supervisor.hpp"
#include "orchard_sim/simulation.hpp"
#include "semantic_feed.hpp"

namespace {
void usage() {
  std::cerr << "usage: semantic_map_check --scenario FILE [--map APRIORI] [--model FILE]\n"
               "                          [--supervisor FILE] [--seed N] [--duration S]\n"
               "                          [--settle S] [--route map|world] [--json OUT]\n"
               "                          [--quiet]\n";
}

struct Ratio {
  std::size_t hit = 0, of = 0;
  void add(bool h) {
    ++of;
    if (h) ++hit;
  }
  double value() const { return of ? static_cast<double>(hit) / static_cast<double>(of) : -1.0; }
  std::string json() const {
    char b[96];
    if (of == 0) {
      std::snprintf(b, sizeof b, "{\"value\": null, \"frames\": 0}");
    } else {
      std::snprintf(b, sizeof b, "{\"value\": %.6f, \"frames\": %zu}", value(), of);
    }
    return b;
  }
  std::string text() const {
    char b[64];
    if (of == 0) return "n/a (no frames)";
    std::snprintf(b, sizeof b, "%.4f (%zu of %zu frames)", value(), hit, of);
    return b;
  }
};
}  // namespace

int main(int argc, char** argv) {
  orchard_evaluation::SimRunArgs args;
  std::string apriori_file, json_out;
  std::string model_file = args.repo_root + "/src/orchard_semantic/config/semantic_model.yaml";
  std::string supervisor_file =
      args.repo_root + "/src/orchard_semantic/config/semantic_supervisor.yaml";
  double settle = 2.0;
  std::string route = "map";
  const int parsed =
      args.parse(argc, argv, "semantic_map_check", usage,
                 [&](const std::string& a, const std::function<std::string()>& next) {
                   if (a == "--map") {
                     apriori_file = next();
                   } else if (a == "--model") {
                     model_file = next();
                   } else if (a == "--supervisor") {
                     supervisor_file = next();
                   } else if (a == "--settle") {
                     settle = std::stod(next());
                   } else if (a == "--route") {
                     route = next();
                   } else if (a == "--json") {
                     json_out = next();
                   } else {
                     return false;
                   }
                   return true;
                 });
  if (parsed != 0) return parsed == 1 ? 0 : 2;
  if (args.scenario.empty() || !(settle >= 0.0) || (route != "map" && route != "world")) {
    usage();
    return 2;
  }
  const std::string& scenario_file = args.scenario;
  const bool quiet = args.quiet;
  try {
    namespace os = orchard_semantic;
    using orchard_map::Label;
    orchard_sim::Scenario scenario = args.load();
    const auto world = std::make_shared<const orchard_map::OrchardMap>(
        orchard_map::OrchardMap::loadFile(scenario.map_file));
    const auto apriori = apriori_file.empty()
                             ? world
                             : std::make_shared<const orchard_map::OrchardMap>(
                                   orchard_map::OrchardMap::loadFile(apriori_file));
    const os::SemanticModel model = os::SemanticModel::loadFile(model_file);
    const auto indices = model.featureIndices(os::IndicatorFrame::names());
    os::ObserverOptions oo;
    oo.floor = 1e-6;  // the nodelet's default ~observer_floor
    os::Observer observer(model.automaton(), oo);
    os::SemanticSupervisor supervisor(os::SemanticSupervisorConfig::loadFile(supervisor_file),
                                      apriori.get());
    const os::SemanticSupervisorConfig& table = supervisor.config();

    const orchard_sim::SimulationParams params;
    orchard_sim::Simulation sim(scenario, world, params, /*open_loop=*/true,
                                route == "world" ? world : apriori);
    os::DatasetBuilder builder(orchard_evaluation::datasetOptions(params));
    orchard_evaluation::SemanticFeed feed(params);

    Ratio flagged, follows, follows_compatible, tolerated_follows, consistent_right, acc_observer,
        acc_map_says;
    double changed_since = -1.0;   // start of the current run of changed frames
    double changed_last = -1e300;  // the last changed frame
    std::size_t recovering = 0;
    std::size_t frames = 0, changed_areas = 0;
    orchard_evaluation::SimProgress progress("semantic_map_check", scenario.duration, quiet);
    while (!sim.finished()) {
      const orchard_sim::SimOutputs& o = sim.step();
      if (o.truth) {
        const auto& s = sim.truth();
        builder.addPose(s.t, {s.x, s.y, s.yaw}, s.speed, s.yaw_rate);
      }
      if (const auto sample = feed.feed(o, builder)) {
        std::vector<double> f;
        f.reserve(indices.size());
        for (std::size_t i : indices) f.push_back(sample->features[i]);
        observer.step(model.inputSymbol(sample->speed, sample->yaw_rate), model.outputSymbol(f));
        const auto z = static_cast<Label>(observer.mostProbableFiltered());
        const auto& truth = sim.truth();
        const orchard_map::Point2 at(truth.x, truth.y);
        const Label real = world->labelAt(at), believed = apriori->labelAt(at);
        const auto& sup = supervisor.update(o.laser->stamp, z, believed);
        ++frames;
        acc_observer.add(z == real);
        acc_map_says.add(believed == real);
        if (!table.isCompatible(real, believed)) {
          if (changed_since < 0.0) {
            changed_since = o.laser->stamp;
            ++changed_areas;
          }
          if (o.laser->stamp - changed_since >= settle) flagged.add(!sup.consistent);
          follows.add(z == real);
          follows_compatible.add(table.isCompatible(z, real));
          changed_last = o.laser->stamp;
        } else {
          changed_since = -1.0;
          if (real != believed) {
            tolerated_follows.add(z == real);
          } else if (o.laser->stamp - changed_last <= table.recovery_hold) {
            ++recovering;
          } else {
            consistent_right.add(sup.consistent);
          }
        }
      }
      progress.update(sim.time());
    }
    progress.done();
    std::printf(
        "semantic_map_check: %s, a-priori map %s: %zu frames, %zu changed areas entered\n"
        "  inconsistency flagged in the changed area (from %.1f s after entering): %s\n"
        "  observer follows the world in the changed area: %s; compatible with it: %s\n"
        "  observer follows the world where the change is tolerated: %s\n"
        "  consistent where the map is right: %s (%zu frames recovering left out)\n"
        "  frame accuracy against the world: observer %s, map says %s\n",
        scenario_file.c_str(), apriori_file.empty() ? "(the world's)" : apriori_file.c_str(),
        frames, changed_areas, settle, flagged.text().c_str(), follows.text().c_str(),
        follows_compatible.text().c_str(), tolerated_follows.text().c_str(),
        consistent_right.text().c_str(), recovering, acc_observer.text().c_str(),
        acc_map_says.text().c_str());
    if (!json_out.empty()) {
      std::ofstream j(json_out);
      if (!j) throw std::runtime_error("cannot write " + json_out);
      j << "{\"scenario\": \"" << scenario_file << "\", \"frames\": " << frames
        << ", \"changed_areas\": " << changed_areas << ", \"settle\": " << settle
        << ",\n \"flagged\": " << flagged.json() << ",\n \"follows_world\": " << follows.json()
        << ",\n \"follows_world_compatible\": " << follows_compatible.json()
        << ", \"recovering\": " << recovering
        << ",\n \"tolerated_follows_world\": " << tolerated_follows.json()
        << ",\n \"consistent_where_right\": " << consistent_right.json()
        << ",\n \"accuracy_observer\": " << acc_observer.json()
        << ",\n \"accuracy_map_says\": " << acc_map_says.json() << "}\n";
      if (!j) throw std::runtime_error("error writing " + json_out);
    }
  } catch (const std::exception& e) {
    std::cerr << "semantic_map_check: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
