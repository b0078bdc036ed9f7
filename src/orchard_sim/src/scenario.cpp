// Scenario file reader (INTERFACES.md "Scenario file"). Every field is validated through
// orchard_common::DataNode, so an error names the file, the field path, the value and why.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "orchard_common/data_file.hpp"
#include "orchard_sim/scenario.hpp"

namespace orchard_sim {

namespace {

using orchard_common::DataNode;

/// Fault types per sensor and the magnitude each takes (number of values, 0 = none).
struct FaultType {
  const char* sensor;
  const char* type;
  std::size_t magnitude_size;
  const char* magnitude;  ///< what the magnitude is, for error messages
};
constexpr FaultType kFaultTypes[] = {
    {"gps", "step", 2, "[dx, dy] in m, map frame"},
    {"gps", "ramp", 2, "[vx, vy] drift in m/s, map frame"},
    {"gps", "freeze", 0, ""},
    {"gps", "dropout", 0, ""},
    {"gps", "noise", 1, "[sigma] in m (> 0)"},
    {"gyro", "bias", 1, "[bias] in rad/s"},
    {"gyro", "scale", 1, "[factor] (> 0)"},
    {"gyro", "freeze", 0, ""},
    {"gyro", "dropout", 0, ""},
    {"encoder", "scale", 1, "[factor] (> 0)"},
    {"encoder", "freeze", 0, ""},
    {"encoder", "dropout", 0, ""},
    {"steering", "offset", 1, "[offset] in rad"},
    {"steering", "freeze", 0, ""},
    {"steering", "dropout", 0, ""},
    {"laser", "blackout", 0, ""},
    {"laser", "dropout", 0, ""},
    {"stereo", "dropout", 0, ""},
    {"stereo", "blackout", 0, ""},
};
constexpr const char* kSensors[] = {"gps", "gyro", "encoder", "steering", "laser", "stereo"};

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

/// Resolves a file named in the scenario: absolute as is; else relative to the scenario
/// file's directory if it exists there, else relative to the repository root. The file
/// must exist (error on `node`, naming both places tried).
std::string resolveExisting(const DataNode& node, const std::string& scenario_file,
                            const std::string& repo_root) {
  namespace fs = std::filesystem;
  const std::string value = node.asString();
  std::vector<std::string> tried;
  if (fs::path(value).is_absolute()) {
    tried.push_back(value);
  } else {
    tried.push_back(orchard_common::resolvePath(value, scenario_file));
    if (!repo_root.empty()) tried.push_back((fs::path(repo_root) / value).string());
  }
  for (const auto& t : tried) {
    std::error_code ec;
    if (fs::is_regular_file(t, ec)) return t;
  }
  node.fail("file not found (tried " + join(tried) + ")");
}

double positive(const DataNode& n) {
  const double v = n.asDouble();
  if (!(v > 0.0)) n.fail("must be > 0");
  return v;
}

double nonNegative(const DataNode& n) {
  const double v = n.asDouble();
  if (v < 0.0) n.fail("must be >= 0");
  return v;
}

ActorSpec readActor(const DataNode& n) {
  if (!n.isMap()) n.fail("an actor must be a map with a `type`");
  ActorSpec a;
  const DataNode type = n["type"];
  const std::string t = type.asString();
  if (t == "person") {
    n.allowOnly({"type", "path", "speed", "start", "end"});
    a.type = ActorSpec::Type::kPerson;
    a.path = n["path"].asPoints2(1);
    a.speed = positive(n["speed"]);
    if (auto s = n.optional("start")) a.start = nonNegative(*s);
  } else if (t == "box") {
    n.allowOnly({"type", "position", "size", "start", "end"});
    a.type = ActorSpec::Type::kBox;
    a.position = n["position"].asPoint2();
    const DataNode size = n["size"];
    size.size(3, 3);
    for (std::size_t i = 0; i < 3; ++i) a.size[static_cast<long>(i)] = positive(size.at(i));
    if (auto s = n.optional("start")) a.start = nonNegative(*s);
  } else {
    type.fail("unknown actor type (allowed: person, box)");
  }
  if (auto e = n.optional("end")) {
    a.end = nonNegative(*e);
    if (a.end <= a.start)
      e->fail("must be after the actor's start (" + std::to_string(a.start) + " s)");
  }
  return a;
}

FaultSpec readFault(const DataNode& n) {
  if (!n.isMap()) n.fail("a fault must be a map with `sensor` and `type`");
  n.allowOnly({"sensor", "type", "start", "duration", "magnitude"});
  FaultSpec f;
  const DataNode sensor = n["sensor"];
  f.sensor = sensor.asString();
  if (std::none_of(std::begin(kSensors), std::end(kSensors),
                   [&](const char* s) { return f.sensor == s; })) {
    std::vector<std::string> all(std::begin(kSensors), std::end(kSensors));
    sensor.fail("unknown sensor (allowed: " + join(all) + ")");
  }
  const DataNode type = n["type"];
  f.type = type.asString();
  const FaultType* spec = nullptr;
  std::vector<std::string> allowed;
  for (const auto& ft : kFaultTypes) {
    if (f.sensor != ft.sensor) continue;
    allowed.emplace_back(ft.type);
    if (f.type == ft.type) spec = &ft;
  }
  if (!spec)
    type.fail("not a fault type of sensor " + f.sensor + " (allowed: " + join(allowed) + ")");
  f.start = nonNegative(n["start"]);
  f.duration = positive(n["duration"]);

  if (spec->magnitude_size == 0) {
    if (n.has("magnitude")) {
      n["magnitude"].fail("a " + f.sensor + " " + f.type + " fault takes no magnitude");
    }
    return f;
  }
  const std::string what = "a " + f.sensor + " " + f.type + " fault";
  if (!n.has("magnitude")) {
    throw orchard_common::DataFileError(n.file(), n.line(), n.path() + ".magnitude", "",
                                        "required for " + what + ": " + spec->magnitude);
  }
  const DataNode mag = n["magnitude"];
  if (mag.isScalar()) {
    f.magnitude = {mag.asDouble()};
  } else {
    f.magnitude = mag.asDoubles(0, 100);
  }
  if (f.magnitude.size() != spec->magnitude_size) {
    mag.fail(what + " takes " + std::to_string(spec->magnitude_size) + " value" +
             (spec->magnitude_size == 1 ? "" : "s") + ": " + spec->magnitude);
  }
  if ((f.type == "scale" || f.type == "noise") && !(f.magnitude[0] > 0.0)) {
    mag.fail("the magnitude of " + what + " must be > 0");
  }
  return f;
}

}  // namespace

Scenario loadScenario(const std::string& path, const std::string& repo_root) {
  const DataNode root = DataNode::loadFile(path);
  root.allowOnly({"map", "mission", "duration", "seed", "season", "trailer", "start", "approach",
                  "actors", "faults"});
  Scenario s;
  s.file = path;
  s.map_file = resolveExisting(root["map"], path, repo_root);

  if (auto m = root.optional("mission")) {
    if (m->isScalar()) {
      s.mission_file = resolveExisting(*m, path, repo_root);
    } else if (m->isMap()) {
      // Re-emitted as text; its content is validated by the mission package.
      const YAML::Node doc = YAML::LoadFile(path);
      YAML::Emitter e;
      e << doc["mission"];
      s.mission_yaml = e.c_str();
    } else {
      m->fail("must be a mission file path or an inline mission map");
    }
  }

  if (auto st = root.optional("start")) {
    st->size(3, 3);
    Eigen::Vector3d v;
    v.x() = st->at(0).asDouble();
    v.y() = st->at(1).asDouble();
    v.z() = st->at(2).asDouble(-2.0 * M_PI, 2.0 * M_PI);  // yaw, rad
    s.start = v;
  }
  if (auto ap = root.optional("approach")) {
    const std::size_t n = ap->size(1, 1000);
    for (std::size_t i = 0; i < n; ++i) {
      const DataNode pt = ap->at(i);
      pt.size(2, 2);
      s.approach.emplace_back(pt.at(0).asDouble(-1e6, 1e6), pt.at(1).asDouble(-1e6, 1e6));
    }
  }
  if (auto d = root.optional("duration")) s.duration = positive(*d);
  if (auto d = root.optional("seed"))
    s.seed = static_cast<std::uint64_t>(d->asInt(0, 0x7fffffffffffffffL));
  if (auto d = root.optional("season")) {
    const std::string season = d->asString();
    if (season == "summer") {
      s.season = Season::kSummer;
    } else if (season == "winter") {
      s.season = Season::kWinter;
    } else {
      d->fail("unknown season (allowed: summer, winter)");
    }
  }
  if (auto d = root.optional("trailer")) s.trailer = d->asBool();

  if (auto actors = root.optional("actors")) {
    const std::size_t n = actors->size();
    for (std::size_t i = 0; i < n; ++i) s.actors.push_back(readActor(actors->at(i)));
  }
  if (auto faults = root.optional("faults")) {
    const std::size_t n = faults->size();
    for (std::size_t i = 0; i < n; ++i) s.faults.push_back(readFault(faults->at(i)));
  }
  return s;
}

}  // namespace orchard_sim
