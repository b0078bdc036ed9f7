// Shared by the simulator nodelet and the bag writer: reading the scenario and map the way
// both do, and the topic names.
#pragma once

#include <memory>
#include <string>

#include "orchard_sim/simulation.hpp"

namespace orchard_sim {

struct Topics {
  std::string scan = "scan";
  std::string cloud = "stereo/points";
  std::string fix = "gps/fix";
  std::string gnss_status = "gps/status";
  std::string ticks = "wheel/ticks";
  std::string steering = "steering/angle";
  std::string imu = "imu/data";
  std::string truth = "sim/ground_truth";
  std::string label = "sim/semantic_label";
  std::string faults = "sim/faults";
  std::string command = "drive/command";
};

/// ROS time of simulation time 0: 2026-06-15 10:00:00 UTC (a summer morning), fixed so runs
/// are reproducible and dates in emulated NMEA are plausible.
constexpr double kSimEpoch = 1781517600.0;

/// Loads the scenario (validated) and its map; `seed_override` >= 0 replaces the seed.
/// Throws orchard_common::DataFileError with file, field and value.
struct LoadedScenario {
  Scenario scenario;
  std::shared_ptr<const orchard_map::OrchardMap> map;
};
LoadedScenario loadScenarioAndMap(const std::string& scenario_file, const std::string& repo_root,
                                  long seed_override);

}  // namespace orchard_sim
