// Rule tables of the mission supervisor, loaded from data and validated.
#include "orchard_mission/rules.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "orchard_common/data_file.hpp"

namespace orchard_mission {

using orchard_common::DataNode;

namespace {
constexpr std::array<const char*, kNumTaskStates> kTaskNames = {"driving_lane", "turning",
                                                                "transit", "paused", "finished"};
constexpr std::array<const char*, 3> kObstacleNames = {"none", "avoid", "halt"};

int idx(Label l) { return static_cast<int>(l) - 1; }

SpeedLimit parseSpeed(const DataNode& n) {
  SpeedLimit s;
  if (n.isScalar()) {
    const std::string v = n.asString();
    if (v == "treatment") {
      s.kind = SpeedLimit::Kind::kTreatment;
      return s;
    }
    if (v == "max") {
      s.kind = SpeedLimit::Kind::kMax;
      return s;
    }
  }
  try {
    s.value = n.asDouble(0.0, 15.0);
  } catch (const orchard_common::DataFileError&) {
    n.fail("must be a speed in m/s (0..15), `treatment` or `max`");
  }
  return s;
}

// `semantic:` / `task:` entries: a name, a list of names, or `all`.
std::vector<int> parseNames(const DataNode& n, bool semantic) {
  std::vector<std::string> names;
  if (n.isScalar()) {
    names.push_back(n.asString());
  } else {
    names = n.asStrings();
    if (names.empty()) n.fail("must name at least one state");
  }
  std::vector<int> out;
  for (const auto& name : names) {
    if (name == "all") {
      const int count = semantic ? orchard_map::kNumLabels : kNumTaskStates;
      for (int i = 0; i < count; ++i) out.push_back(i);
      continue;
    }
    if (semantic) {
      const auto l = orchard_map::labelFromName(name);
      if (!l) {
        n.fail("unknown semantic state `" + name +
               "` (open_field, headland, dense_trees, sparse_trees, end_of_row, all)");
      }
      out.push_back(idx(*l));
    } else {
      const auto t = taskStateFromName(name);
      if (!t) {
        n.fail("unknown task state `" + name +
               "` (driving_lane, turning, transit, paused, finished, all)");
      }
      out.push_back(static_cast<int>(*t));
    }
  }
  return out;
}

ModeRule parseOverlay(const DataNode& n, const std::string& name) {
  ModeRule m;
  m.name = name;
  if (auto v = n.optional("max_speed")) {
    if (!(v->isScalar() && v->asString() == "none")) m.max_speed = parseSpeed(*v);
  }
  m.tools = n.get("tools", true);
  m.avoid = n.get("avoid", true);
  m.stop = n.get("stop", false);
  return m;
}

}  // namespace

const char* taskStateName(TaskState t) { return kTaskNames[static_cast<std::size_t>(t)]; }

std::optional<TaskState> taskStateFromName(const std::string& name) {
  for (std::size_t i = 0; i < kTaskNames.size(); ++i) {
    if (name == kTaskNames[i]) return static_cast<TaskState>(i);
  }
  return std::nullopt;
}

const char* obstacleBehaviourName(ObstacleBehaviour b) {
  return kObstacleNames[static_cast<std::size_t>(b)];
}

std::optional<ObstacleBehaviour> obstacleBehaviourFromName(const std::string& name) {
  for (std::size_t i = 0; i < kObstacleNames.size(); ++i) {
    if (name == kObstacleNames[i]) return static_cast<ObstacleBehaviour>(i);
  }
  return std::nullopt;
}

ObstacleBehaviour stricter(ObstacleBehaviour a, ObstacleBehaviour b) {
  return static_cast<int>(a) >= static_cast<int>(b) ? a : b;
}

double SpeedLimit::resolve(double treatment_speed, double max_speed) const {
  switch (kind) {
    case Kind::kTreatment:
      return treatment_speed;
    case Kind::kMax:
      return max_speed;
    case Kind::kValue:
      return value;
  }
  return 0.0;
}

Rules Rules::load(const DataNode& root) {
  root.allowOnly(
      {"table", "localisation_modes", "semantic_supervisor", "self_start", "stall", "passing"});
  Rules r;
  std::array<std::array<int, kNumTaskStates>, orchard_map::kNumLabels> set{};
  for (auto& row : set) row.fill(-1);
  const DataNode table = root["table"];
  const std::size_t n = table.size(1);
  for (std::size_t i = 0; i < n; ++i) {
    const DataNode e = table.at(i);
    e.allowOnly({"semantic", "task", "max_speed", "obstacle", "tools", "reduced_rpm"});
    RuleCell c;
    c.max_speed = parseSpeed(e["max_speed"]);
    const DataNode ob = e["obstacle"];
    const auto b = obstacleBehaviourFromName(ob.asString());
    if (!b) ob.fail("must be none, avoid or halt");
    c.obstacle = *b;
    c.tools = e["tools"].asBool();
    c.reduced_rpm = e["reduced_rpm"].asBool();
    for (int s : parseNames(e["semantic"], true)) {
      for (int t : parseNames(e["task"], false)) {
        if (set[s][t] >= 0) {
          std::ostringstream o;
          o << "combination " << orchard_map::labelName(static_cast<Label>(s + 1)) << " x "
            << kTaskNames[t] << " is already given by table[" << set[s][t] << "]";
          e.fail(o.str());
        }
        set[s][t] = static_cast<int>(i);
        r.table_[s][t] = c;
      }
    }
  }
  for (int s = 0; s < orchard_map::kNumLabels; ++s) {
    for (int t = 0; t < kNumTaskStates; ++t) {
      if (set[s][t] < 0) {
        table.fail(std::string("combination ") + orchard_map::labelName(static_cast<Label>(s + 1)) +
                   " x " + kTaskNames[t] + " is not covered (every one must be)");
      }
    }
  }
  const DataNode modes = root["localisation_modes"];
  for (const std::string& name : modes.keys()) {
    const DataNode m = modes[name];
    m.allowOnly({"max_speed", "tools", "avoid", "stop"});
    r.modes_.push_back(parseOverlay(m, name));
  }
  if (!r.mode("lost")) modes.fail("must list the mode `lost`");
  if (!r.mode("lost")->stop) modes["lost"].fail("mode `lost` must have stop: true");
  const DataNode sem = root["semantic_supervisor"];
  if (auto c = sem.optional("compatible")) {
    c->fail(
        "the compatibility table is the semantic supervisor's alone "
        "(orchard_semantic config/semantic_supervisor.yaml `compatible:`); the mission acts on "
        "its verdict (/semantic/state consistent) and must not keep a second table: remove it");
  }
  sem.allowOnly({"inconsistent"});
  const DataNode inc = sem["inconsistent"];
  inc.allowOnly({"max_speed", "tools", "avoid"});
  r.inconsistent_ = parseOverlay(inc, "inconsistent");
  if (const auto ss = root.optional("self_start")) r.self_start_ = SelfStartParams::load(*ss);
  if (const auto ps = root.optional("passing")) r.passing_ = PassingParams::load(*ps);
  if (const auto st = root.optional("stall")) {
    r.stall_ = StallParams::load(*st);
    // A fresh plan round what blocks is an avoidance manoeuvre: only where the table allows one.
    for (int l = 1; l <= orchard_map::kNumLabels; ++l) {
      const auto& acts = r.stall_->rule(static_cast<Label>(l)).actions;
      if (std::find(acts.begin(), acts.end(), StallAction::kReplan) == acts.end()) continue;
      bool avoid = false;
      for (const RuleCell& c : r.table_[static_cast<std::size_t>(l - 1)])
        avoid = avoid || c.obstacle == ObstacleBehaviour::kAvoid;
      if (!avoid)
        (*st)["states"][orchard_map::labelName(static_cast<Label>(l))]["try"].fail(
            "replan where the table never allows avoidance");
    }
  }
  if (r.inconsistent_.tools)
    inc["tools"].fail("must be false (SPEC.md: no tools on inconsistency)");
  return r;
}

Rules Rules::loadFile(const std::string& path) { return load(DataNode::loadFile(path)); }

Rules Rules::loadString(const std::string& yaml, const std::string& source) {
  return load(DataNode::loadString(yaml, source));
}

const RuleCell& Rules::cell(Label semantic, TaskState task) const {
  return table_.at(static_cast<std::size_t>(idx(semantic))).at(static_cast<std::size_t>(task));
}

const ModeRule* Rules::mode(const std::string& name) const {
  for (const auto& m : modes_) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

void Rules::requireModes(const std::vector<std::string>& names) const {
  std::string missing;
  for (const auto& n : names) {
    if (!mode(n)) missing += (missing.empty() ? "" : ", ") + n;
  }
  if (!missing.empty()) {
    throw std::invalid_argument("mission rules: localisation_modes does not cover: " + missing);
  }
}

Action Rules::evaluate(TaskState task, Label map_state, Label detected, bool semantic_consistent,
                       const std::string& localisation_mode, double treatment_speed,
                       double max_speed) const {
  Action a;
  // The semantic supervisor's verdict, with its table and holds (no per-frame check here: it
  // would bypass the recovery hold).
  const bool ok = semantic_consistent;
  const RuleCell& c = cell(map_state, task);
  a.semantic = map_state;
  a.semantic_consistent = ok;
  a.max_speed = c.max_speed.resolve(treatment_speed, max_speed);
  a.obstacle = c.obstacle;
  a.tools_allowed = c.tools;
  a.reduced_rpm = c.reduced_rpm;
  if (!ok) {
    // Map and sensors disagree: the stricter of both states' rows, no tools.
    const RuleCell& d = cell(detected, task);
    a.max_speed = std::min(a.max_speed, d.max_speed.resolve(treatment_speed, max_speed));
    a.obstacle = stricter(a.obstacle, d.obstacle);
    a.reduced_rpm = a.reduced_rpm || d.reduced_rpm;
    a.tools_allowed = false;
    if (inconsistent_.max_speed) {
      a.max_speed =
          std::min(a.max_speed, inconsistent_.max_speed->resolve(treatment_speed, max_speed));
    }
    if (!inconsistent_.avoid && a.obstacle == ObstacleBehaviour::kAvoid) {
      a.obstacle = ObstacleBehaviour::kHalt;
    }
    a.reasons.push_back(std::string("semantic inconsistent: map ") +
                        orchard_map::labelName(map_state) + ", sensors " +
                        orchard_map::labelName(detected));
  }
  const ModeRule* m = mode(localisation_mode);
  if (!m) {
    m = mode("lost");
    a.reasons.push_back("unknown localisation mode `" + localisation_mode + "`: treated as lost");
  }
  if (m->max_speed)
    a.max_speed = std::min(a.max_speed, m->max_speed->resolve(treatment_speed, max_speed));
  if (!m->tools && a.tools_allowed) {
    a.tools_allowed = false;
    a.reasons.push_back("localisation " + m->name + ": no tools");
  }
  if (!m->avoid && a.obstacle == ObstacleBehaviour::kAvoid) {
    a.obstacle = ObstacleBehaviour::kHalt;
    a.reasons.push_back("localisation " + m->name + ": no avoidance");
  }
  if (m->stop) {
    a.stop = true;
    a.max_speed = 0.0;
    a.tools_allowed = false;
    a.obstacle = ObstacleBehaviour::kHalt;
    a.reasons.push_back("localisation " + m->name + ": stop");
  }
  a.max_speed = std::max(0.0, std::min(a.max_speed, max_speed));
  return a;
}

}  // namespace orchard_mission
