// A simulated run (INTERFACES.md "Scenario file"): map, mission, duration, seed, season,
// actors and scripted faults. ROS-free; loadScenario validates every field and throws
// orchard_common::DataFileError naming file, field and value.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace orchard_sim {

using Point2 = Eigen::Vector2d;

enum class Season { kSummer, kWinter };

struct ActorSpec {
  enum class Type { kPerson, kBox };
  Type type = Type::kPerson;
  // person: walks `path` at `speed` from time `start` (s), then stays at the last point;
  // not present before `start`.
  std::vector<Point2> path;
  double speed = 0.8;
  double start = 0.0;
  /// Both kinds: gone from `end` on (s; infinity = stays). A person who waits and leaves, a
  /// crate that is taken away.
  double end = std::numeric_limits<double>::infinity();
  // box: present at `position` from `start` on; size = [x, y, z] in m.
  Point2 position{0.0, 0.0};
  Eigen::Vector3d size{0.5, 0.5, 1.0};
};

/// One scripted fault. Times in s from the first /sim/ground_truth stamp (t = 0).
/// sensor: gps | gyro | encoder | steering | laser | stereo
/// type (per sensor, see kFaultTypes in scenario.cpp):
///   gps: step (magnitude [dx, dy] m, map frame), ramp (drift [vx, vy] m/s from the start,
///        map frame), freeze, dropout, noise (magnitude [sigma m])
///   gyro: bias (magnitude [rad/s]), scale (magnitude [factor]), freeze, dropout
///   encoder: scale (magnitude [factor]), freeze, dropout
///   steering: offset (magnitude [rad]), freeze, dropout
///   laser: blackout (no returns at all: +Inf), dropout (no messages)
///   stereo: dropout (no messages), blackout (empty clouds)
struct FaultSpec {
  std::string sensor;
  std::string type;
  double start = 0.0;
  double duration = 0.0;
  std::vector<double> magnitude;  ///< empty where the type takes none
  bool activeAt(double t) const { return t >= start && t < start + duration; }
};

struct Scenario {
  std::string file;      ///< where it was loaded from
  std::string map_file;  ///< resolved: absolute, or relative to the repository root
                         ///< or to the scenario file (INTERFACES.md)
  std::optional<std::string> mission_file;  ///< `mission:` given as a path (resolved)
  std::string mission_yaml;                 ///< `mission:` given inline, re-emitted as YAML text
  double duration = 600.0;                  ///< s
  std::uint64_t seed = 1;
  Season season = Season::kSummer;
  std::vector<ActorSpec> actors;
  std::vector<FaultSpec> faults;
  bool trailer = false;  ///< optional `trailer: true` (sprayer trailer: no reversing)
  /// Optional `start: [x, y, yaw]` (map frame, yaw in rad): where the tractor stands at t = 0
  /// (default: the start of the default route, the south end of the first lane).
  std::optional<Eigen::Vector3d> start;
  /// Optional `approach: [[x, y], ...]` (map frame): waypoints the OPEN-LOOP route drives
  /// before the default route, joined to its first lane by a straight lead of 8 m along the
  /// lane (e.g. from a farm road in open field); without `start:` the tractor stands on the
  /// first waypoint facing the next. Ignored in closed loop (the mission is driven from the
  /// default route's start or `start:`, where the stack is told the tractor stands).
  std::vector<Eigen::Vector2d> approach;
};

/// Loads a scenario. `repo_root` is used to resolve relative map/mission paths when the
/// path does not exist relative to the scenario file.
Scenario loadScenario(const std::string& path, const std::string& repo_root);

/// Faults active at time t, in file order.
std::vector<const FaultSpec*> activeFaults(const Scenario& s, double t);
/// The first fault of `sensor` active at t, or nullptr.
const FaultSpec* activeFault(const Scenario& s, const std::string& sensor, double t);

}  // namespace orchard_sim
