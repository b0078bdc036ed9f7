#include "sim_io.hpp"

namespace orchard_sim {

LoadedScenario loadScenarioAndMap(const std::string& scenario_file, const std::string& repo_root,
                                  long seed_override) {
  LoadedScenario l;
  l.scenario = loadScenario(scenario_file, repo_root);
  if (seed_override >= 0) l.scenario.seed = static_cast<std::uint64_t>(seed_override);
  l.map = std::make_shared<const orchard_map::OrchardMap>(
      orchard_map::OrchardMap::loadFile(l.scenario.map_file));
  return l;
}

}  // namespace orchard_sim
