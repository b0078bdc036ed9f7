// Scenario file reader: the shipped scenarios, path resolution, validation errors, faults.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_sim/scenario.hpp"
#include "orchard_sim/simulation.hpp"

namespace orchard_sim {
namespace {

namespace fs = std::filesystem;
using orchard_common::DataFileError;

const std::string kRepo = ORCHARD_REPO_DIR;

class TempDir {
 public:
  TempDir() {
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::replace(name.begin(), name.end(), '/', '_');
    dir_ = fs::temp_directory_path() /
           ("orchard_sim_scenario_" + std::to_string(::getpid()) + "_" + name);
    fs::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::string path() const { return dir_.string(); }

 private:
  fs::path dir_;
};

TEST(Scenario, ShippedDefaultLoads) {
  const Scenario s = loadScenario(kRepo + "/scenarios/default.yaml", kRepo);
  EXPECT_TRUE(fs::exists(s.map_file)) << s.map_file;
  EXPECT_EQ(fs::path(s.map_file).filename(), "default_orchard.yaml");
  EXPECT_FALSE(s.mission_file.has_value());  // the default serpentine mission
  EXPECT_TRUE(s.mission_yaml.empty());
  EXPECT_DOUBLE_EQ(s.duration, 1500.0);  // the whole mission; the run ends with it
  EXPECT_EQ(s.seed, 1u);
  EXPECT_EQ(s.season, Season::kSummer);
  EXPECT_TRUE(s.trailer);  // a sprayer trailer: forward-only turns
  ASSERT_TRUE(s.start.has_value());
  EXPECT_NEAR(s.start->x(), 2.25, 1e-12);  // the default route's start, facing north
  EXPECT_NEAR(s.start->z(), M_PI / 2, 1e-6);
  ASSERT_EQ(s.actors.size(), 2u);
  EXPECT_EQ(s.actors[0].type, ActorSpec::Type::kPerson);
  EXPECT_NEAR(s.actors[0].start, 125.0, 1e-12);
  EXPECT_EQ(s.actors[1].type, ActorSpec::Type::kBox);
  EXPECT_NEAR(s.actors[1].end, 420.0, 1e-12);  // the crate is taken away
  // The brief's fault list: each of these at least once, and a 2 m GPS step.
  auto has = [&](const char* sensor, const char* type) {
    for (const auto& f : s.faults) {
      if (f.sensor == sensor && f.type == type) return true;
    }
    return false;
  };
  for (auto [sensor, type] : {std::pair{"gps", "step"},
                              {"gps", "freeze"},
                              {"gps", "dropout"},
                              {"gyro", "bias"},
                              {"steering", "offset"},
                              {"laser", "blackout"},
                              {"stereo", "dropout"}}) {
    EXPECT_TRUE(has(sensor, type)) << sensor << " " << type;
  }
  EXPECT_EQ(s.faults[0].magnitude, (std::vector<double>{2.0, 0.0}));
  for (const auto& f : s.faults) EXPECT_LT(f.start + f.duration, s.duration);
}

TEST(Scenario, ShippedFaultFreeAndWinterLoad) {
  const Scenario ff = loadScenario(kRepo + "/scenarios/fault_free.yaml", kRepo);
  EXPECT_TRUE(ff.faults.empty());
  EXPECT_TRUE(ff.actors.empty());
  EXPECT_EQ(ff.season, Season::kSummer);
  const Scenario w = loadScenario(kRepo + "/scenarios/winter.yaml", kRepo);
  EXPECT_EQ(w.season, Season::kWinter);
  EXPECT_FALSE(w.faults.empty());
  for (double t = 0.0; t < 600.0; t += 1.0) EXPECT_TRUE(activeFaults(ff, t).empty());
}

TEST(Scenario, MapResolvedNextToTheScenarioFirstThenTheRepository) {
  TempDir tmp;
  // Only in the repository: resolved against repo_root.
  const std::string a = tmp.write("a.yaml", "map: maps/default_orchard.yaml\n");
  EXPECT_EQ(fs::canonical(loadScenario(a, kRepo).map_file),
            fs::canonical(kRepo + "/maps/default_orchard.yaml"));
  // Next to the scenario too: that one wins.
  fs::create_directories(tmp.path() + "/maps");
  tmp.write("maps/default_orchard.yaml", "name: local\n");
  EXPECT_EQ(fs::canonical(loadScenario(a, kRepo).map_file),
            fs::canonical(tmp.path() + "/maps/default_orchard.yaml"));
  // Absolute paths are taken as they are.
  const std::string abs = kRepo + "/maps/default_orchard.yaml";
  const std::string b = tmp.write("b.yaml", "map: " + abs + "\n");
  EXPECT_EQ(loadScenario(b, "").map_file, abs);
}

TEST(Scenario, MissionAsPathOrInline) {
  TempDir tmp;
  tmp.write("m.yaml", "tasks: []\n");
  const std::string map = kRepo + "/maps/default_orchard.yaml";
  const Scenario a =
      loadScenario(tmp.write("a.yaml", "map: " + map + "\nmission: m.yaml\n"), kRepo);
  ASSERT_TRUE(a.mission_file.has_value());
  EXPECT_EQ(fs::canonical(*a.mission_file), fs::canonical(tmp.path() + "/m.yaml"));
  EXPECT_TRUE(a.mission_yaml.empty());

  const Scenario b = loadScenario(
      tmp.write("b.yaml", "map: " + map +
                              "\nmission:\n  tasks:\n    - {type: lane, lane: d01|d02}\n"
                              "    - {type: lane, lane: d03|d04, spray: true}\n"),
      kRepo);
  EXPECT_FALSE(b.mission_file.has_value());
  // Re-emitted text parses back to the same content.
  const YAML::Node m = YAML::Load(b.mission_yaml);
  ASSERT_TRUE(m["tasks"].IsSequence());
  ASSERT_EQ(m["tasks"].size(), 2u);
  EXPECT_EQ(m["tasks"][1]["lane"].as<std::string>(), "d03|d04");
  EXPECT_TRUE(m["tasks"][1]["spray"].as<bool>());
}

TEST(Scenario, StartPoseIsWhereTheTractorStands) {
  TempDir tmp;
  const std::string path =
      tmp.write("start.yaml", "map: maps/default_orchard.yaml\nstart: [70.5, -6.0, 1.5707963]\n");
  const Scenario s = loadScenario(path, kRepo);
  ASSERT_TRUE(s.start.has_value());
  auto map = std::make_shared<const orchard_map::OrchardMap>(
      orchard_map::OrchardMap::loadFile(s.map_file));
  Simulation sim(s, map, SimulationParams(), false);
  EXPECT_DOUBLE_EQ(sim.truth().x, 70.5);
  EXPECT_DOUBLE_EQ(sim.truth().y, -6.0);
  EXPECT_NEAR(sim.truth().yaw, M_PI / 2, 1e-6);
  // Without `start:` the tractor stands at the default route's start (lane d01|d02, south).
  const Scenario d = loadScenario(tmp.write("d.yaml", "map: maps/default_orchard.yaml\n"), kRepo);
  EXPECT_FALSE(d.start.has_value());
  Simulation sd(d, map, SimulationParams(), false);
  EXPECT_NEAR(sd.truth().x, sd.route().points[0].p.x(), 1e-9);
  EXPECT_NEAR(sd.truth().y, sd.route().points[0].p.y(), 1e-9);
}

TEST(Scenario, TheApproachIsDrivenOpenLoopOnlyAndClosedLoopStartsWhereTheStackIsTold) {
  TempDir tmp;
  // From the road (open field) at y = -26 towards the first lane.
  const Scenario s =
      loadScenario(tmp.write("a.yaml",
                             "map: maps/default_orchard.yaml\n"
                             "approach: [[40.0, -26.0], [8.0, -26.0], [2.25, -20.0]]\n"),
                   kRepo);
  ASSERT_EQ(s.approach.size(), 3u);
  auto map = std::make_shared<const orchard_map::OrchardMap>(
      orchard_map::OrchardMap::loadFile(s.map_file));
  const Simulation plain(
      loadScenario(tmp.write("p.yaml", "map: maps/default_orchard.yaml\n"), kRepo), map,
      SimulationParams(), true);
  const Point2 lane_start = plain.route().points[0].p;
  // Open loop: on the first waypoint facing the next, and the route reaches the lane's start.
  Simulation open(s, map, SimulationParams(), true);
  EXPECT_DOUBLE_EQ(open.truth().x, 40.0);
  EXPECT_DOUBLE_EQ(open.truth().y, -26.0);
  EXPECT_NEAR(open.truth().yaw, M_PI, 1e-9);
  const auto& pts = open.route().points;
  const auto at_lane = std::find_if(pts.begin(), pts.end(), [&](const RoutePoint& rp) {
    return (rp.p - lane_start).norm() < 1e-9;
  });
  ASSERT_NE(at_lane, pts.end());
  EXPECT_EQ(open.route().tasks[static_cast<std::size_t>(pts.front().task)], "approach");
  // Closed loop: at the default route's start, where check_scenario tells the stack it stands.
  Simulation closed(s, map, SimulationParams(), false);
  EXPECT_NEAR(closed.truth().x, lane_start.x(), 1e-9);
  EXPECT_NEAR(closed.truth().y, lane_start.y(), 1e-9);
  // A waypoint is two numbers.
  EXPECT_THROW(
      loadScenario(tmp.write("b.yaml", "map: maps/default_orchard.yaml\napproach: [[1.0]]\n"),
                   kRepo),
      DataFileError);
}

TEST(Scenario, ScalarMagnitudeIsAOneElementList) {
  TempDir tmp;
  const Scenario s = loadScenario(
      tmp.write("s.yaml",
                "map: " + kRepo +
                    "/maps/default_orchard.yaml\n"
                    "trailer: true\n"
                    "faults:\n"
                    "  - {sensor: gyro, type: bias, start: 1, duration: 2, magnitude: 0.02}\n"
                    "  - {sensor: encoder, type: scale, start: 0, duration: 1e9, "
                    "magnitude: [1.05]}\n"),
      kRepo);
  ASSERT_EQ(s.faults.size(), 2u);
  EXPECT_EQ(s.faults[0].magnitude, std::vector<double>{0.02});
  EXPECT_EQ(s.faults[1].magnitude, std::vector<double>{1.05});
  EXPECT_DOUBLE_EQ(s.faults[1].duration, 1e9);
  EXPECT_TRUE(s.trailer);
}

TEST(Scenario, FaultWindowsAreHalfOpen) {
  Scenario s;
  FaultSpec a;
  a.sensor = "gps";
  a.type = "freeze";
  a.start = 10.0;
  a.duration = 5.0;
  FaultSpec b = a;
  b.sensor = "laser";
  b.type = "blackout";
  b.start = 12.0;
  b.duration = 10.0;
  s.faults = {a, b};
  EXPECT_TRUE(activeFaults(s, 9.999).empty());
  ASSERT_EQ(activeFaults(s, 10.0).size(), 1u);  // [start, start + duration)
  EXPECT_EQ(activeFaults(s, 10.0)[0], &s.faults[0]);
  EXPECT_EQ(activeFaults(s, 13.0).size(), 2u);
  ASSERT_EQ(activeFaults(s, 15.0).size(), 1u);  // gps ended at 15.0 exactly
  EXPECT_EQ(activeFaults(s, 15.0)[0]->sensor, "laser");
  EXPECT_TRUE(activeFaults(s, 22.0).empty());
  EXPECT_EQ(activeFault(s, "gps", 14.9), &s.faults[0]);
  EXPECT_EQ(activeFault(s, "gps", 15.0), nullptr);
  EXPECT_EQ(activeFault(s, "stereo", 13.0), nullptr);
}

// Each mistake must fail with a DataFileError that names the file, the field and (where
// there is one) the offending value.
struct Mistake {
  const char* name;
  std::string body;  // appended to a valid `map:` line
  const char* field;
  const char* value;  // expected in the error's value text; "" when the field is missing
};

class ScenarioMistakes : public ::testing::TestWithParam<Mistake> {};

TEST_P(ScenarioMistakes, ErrorNamesFileFieldAndValue) {
  TempDir tmp;
  const Mistake& m = GetParam();
  const std::string map_line = std::string(m.name) == std::string("missing_map_file")
                                   ? ""
                                   : "map: maps/default_orchard.yaml\n";
  const std::string path = tmp.write("bad.yaml", map_line + m.body);
  try {
    loadScenario(path, kRepo);
    FAIL() << m.name << ": no error";
  } catch (const DataFileError& e) {
    EXPECT_EQ(e.file(), path) << m.name;
    EXPECT_EQ(e.field(), m.field) << m.name << ": " << e.what();
    EXPECT_NE(e.value().find(m.value), std::string::npos) << m.name << ": " << e.what();
    EXPECT_NE(std::string(e.what()).find(m.field), std::string::npos) << e.what();
    EXPECT_GT(e.line(), 0) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Validation, ScenarioMistakes,
    ::testing::Values(
        Mistake{"bad_sensor",
                "faults:\n  - {sensor: lidar, type: dropout, start: 1, duration: 1}\n",
                "faults[0].sensor", "lidar"},
        Mistake{"bad_type_for_sensor",
                "faults:\n  - {sensor: gps, type: bias, start: 1, duration: 1, magnitude: 1}\n",
                "faults[0].type", "bias"},
        Mistake{"laser_has_no_freeze",
                "faults:\n  - {sensor: laser, type: freeze, start: 1, duration: 1}\n",
                "faults[0].type", "freeze"},
        Mistake{"negative_duration",
                "faults:\n  - {sensor: gps, type: dropout, start: 1, duration: -2}\n",
                "faults[0].duration", "-2"},
        Mistake{"zero_duration",
                "faults:\n  - {sensor: gps, type: dropout, start: 1, duration: 0}\n",
                "faults[0].duration", "0"},
        Mistake{"negative_start",
                "faults:\n  - {sensor: gps, type: dropout, start: -1, duration: 2}\n",
                "faults[0].start", "-1"},
        Mistake{"missing_magnitude",
                "faults:\n  - {sensor: gyro, type: bias, start: 1, duration: 2}\n",
                "faults[0].magnitude", ""},
        Mistake{"wrong_magnitude_length",
                "faults:\n  - {sensor: gps, type: step, start: 1, duration: 2, magnitude: [1.0]}\n",
                "faults[0].magnitude", "1.0"},
        Mistake{"magnitude_not_taken",
                "faults:\n  - {sensor: gps, type: freeze, start: 1, duration: 2, magnitude: 3}\n",
                "faults[0].magnitude", "3"},
        Mistake{
            "zero_scale",
            "faults:\n  - {sensor: encoder, type: scale, start: 1, duration: 2, magnitude: 0}\n",
            "faults[0].magnitude", "0"},
        Mistake{"unknown_top_field", "sead: 3\n", "sead", ""},
        Mistake{"unknown_fault_field",
                "faults:\n  - {sensor: gps, type: dropout, start: 1, duration: 2, amplitude: 1}\n",
                "faults[0].amplitude", ""},
        Mistake{"bad_season", "season: autumn\n", "season", "autumn"},
        Mistake{"missing_map_file", "map: maps/no_such_orchard.yaml\n", "map",
                "maps/no_such_orchard.yaml"},
        Mistake{"bad_actor_type", "actors:\n  - {type: tractor, position: [1, 2]}\n",
                "actors[0].type", "tractor"},
        Mistake{"negative_box_size",
                "actors:\n  - {type: box, position: [1, 2], size: [0.5, -0.5, 1.0]}\n",
                "actors[0].size[1]", "-0.5"},
        Mistake{"person_without_path", "actors:\n  - {type: person, speed: 1.0}\n",
                "actors[0].path", ""},
        Mistake{"start_pose_too_short", "start: [1, 2]\n", "start", ""},
        Mistake{"start_yaw_in_degrees", "start: [1, 2, 90]\n", "start[2]", "90"},
        Mistake{"actor_end_before_start",
                "actors:\n  - {type: box, position: [1, 2], size: [1, 1, 1], start: 5, end: 2}\n",
                "actors[0].end", "2"},
        Mistake{"person_zero_speed",
                "actors:\n  - {type: person, path: [[0, 0], [1, 1]], speed: 0}\n",
                "actors[0].speed", "0"},
        Mistake{"negative_scenario_duration", "duration: -5\n", "duration", "-5"},
        Mistake{"fractional_seed", "seed: 1.5\n", "seed", "1.5"},
        Mistake{"negative_seed", "seed: -1\n", "seed", "-1"},
        Mistake{"bad_trailer", "trailer: maybe\n", "trailer", "maybe"},
        Mistake{"missing_mission_file", "mission: missions/none.yaml\n", "mission",
                "missions/none.yaml"}),
    [](const ::testing::TestParamInfo<Mistake>& info) { return std::string(info.param.name); });

TEST(Scenario, MissingMapFieldAndMissingFile) {
  TempDir tmp;
  const std::string path = tmp.write("nomap.yaml", "duration: 10\n");
  try {
    loadScenario(path, kRepo);
    FAIL();
  } catch (const DataFileError& e) {
    EXPECT_EQ(e.field(), "map");
  }
  EXPECT_THROW(loadScenario(tmp.path() + "/does_not_exist.yaml", kRepo), DataFileError);
}

}  // namespace
}  // namespace orchard_sim
