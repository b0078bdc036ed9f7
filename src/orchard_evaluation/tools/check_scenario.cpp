// Validates a scenario for a closed-loop run (scripts/demo) and resolves what the stack is
// given, before anything is launched: the scenario itself (orchard_sim), the world map it
// builds, the a-priori map of the stack (the scenario's own map unless --map gives another,
// to stage map errors) and the mission (the scenario's `mission:`, a path or inline, checked
// against the STACK's map; none: the default serpentine of that map).
//
// usage: check_scenario --scenario FILE [--map FILE] [--mission-out FILE] [--repo-root DIR]
//
// Prints shell-readable lines (key=value, values single-quoted):
//   world_map  the map the simulator builds (the scenario's `map:`)
//   stack_map  the a-priori map of the stack
//   mission    the mission file the stack executes ('' = default mission of stack_map); an
//              inline mission is written to --mission-out and named here
//   tasks      the number of tasks of that mission
//   start      where the tractor stands at t = 0 as "x y yaw": the scenario's `start:`, or
//              the start of the simulator's default route when it has none
//   trailer    true | false
// Bad input: exit 2 with the file, field and value on stderr.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_map/orchard_map.hpp"
#include "orchard_mission/mission.hpp"
#include "orchard_sim/route.hpp"
#include "orchard_sim/scenario.hpp"

namespace {

void usage() {
  std::cerr << "usage: check_scenario --scenario FILE [--map FILE] [--mission-out FILE]\n"
               "                      [--repo-root DIR]\n";
}

std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_file, map_override, mission_out, repo_root = ORCHARD_REPO_DIR;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "check_scenario: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--scenario") {
      scenario_file = value();
    } else if (a == "--map") {
      map_override = value();
    } else if (a == "--mission-out") {
      mission_out = value();
    } else if (a == "--repo-root") {
      repo_root = value();
    } else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else {
      std::cerr << "check_scenario: unknown argument '" << a << "'\n";
      usage();
      return 2;
    }
  }
  if (scenario_file.empty()) {
    usage();
    return 2;
  }
  try {
    const orchard_sim::Scenario s = orchard_sim::loadScenario(scenario_file, repo_root);
    // The world: validated here, not in the simulator.
    const orchard_map::OrchardMap world = orchard_map::OrchardMap::loadFile(s.map_file);
    const std::string stack_map = map_override.empty() ? s.map_file : map_override;
    const orchard_map::OrchardMap map = orchard_map::OrchardMap::loadFile(stack_map);
    orchard_mission::TractorSpec tractor;
    tractor.trailer = s.trailer;
    std::string mission_file;
    orchard_mission::Mission mission;
    if (s.mission_file) {
      mission_file = *s.mission_file;
      mission = orchard_mission::loadMissionFile(mission_file, map);
    } else if (!s.mission_yaml.empty()) {
      mission = orchard_mission::loadMissionString(s.mission_yaml,
                                                   scenario_file + " (field 'mission')", map);
      if (mission_out.empty()) {
        std::cerr << "check_scenario: " << scenario_file
                  << ": an inline 'mission' needs --mission-out to be written to\n";
        return 2;
      }
      std::ofstream out(mission_out);
      out << s.mission_yaml << "\n";
      if (!out) {
        std::cerr << "check_scenario: cannot write " << mission_out << "\n";
        return 2;
      }
      mission_file = mission_out;
    } else {
      mission = orchard_mission::defaultMission(map, tractor);
    }
    std::ostringstream start;
    start.precision(10);
    if (s.start) {
      start << (*s.start)(0) << " " << (*s.start)(1) << " " << (*s.start)(2);
    } else {
      // The simulator puts the tractor at the start of its default route of the world.
      const orchard_sim::Route route =
          orchard_sim::makeSerpentineRoute(world, orchard_sim::RouteParams());
      if (route.points.size() >= 2) {
        const auto d = route.points[1].p - route.points[0].p;
        start << route.points[0].p.x() << " " << route.points[0].p.y() << " "
              << std::atan2(d.y(), d.x());
      }
    }
    std::cout << "world_map=" << quoted(s.map_file) << "\n"
              << "stack_map=" << quoted(stack_map) << "\n"
              << "mission=" << quoted(mission_file) << "\n"
              << "tasks=" << mission.tasks.size() << "\n"
              << "start=" << quoted(start.str()) << "\n"
              << "trailer=" << (s.trailer ? "true" : "false") << "\n";
  } catch (const orchard_common::DataFileError& e) {
    std::cerr << "check_scenario: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "check_scenario: " << scenario_file << ": " << e.what() << "\n";
    return 2;
  }
  return 0;
}
