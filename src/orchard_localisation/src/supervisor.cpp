#include "orchard_localisation/supervisor.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "orchard_common/data_file.hpp"

namespace orchard_localisation {

using orchard_common::DataNode;

bool ModeCondition::matches(const std::vector<bool>& usable) const {
  for (std::size_t s : all)
    if (!usable[s]) return false;
  for (std::size_t s : none)
    if (usable[s]) return false;
  if (any.empty()) return true;
  for (const auto& group : any) {
    if (std::all_of(group.begin(), group.end(), [&](std::size_t s) { return usable[s]; }))
      return true;
  }
  return false;
}

namespace {

std::string vectorText(const std::vector<std::string>& sensors, const std::vector<bool>& v) {
  std::string out = "{";
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    out += (i ? ", " : "") + sensors[i] + "=" + (v[i] ? "1" : "0");
  }
  return out + "}";
}

std::vector<bool> vectorOf(unsigned mask, std::size_t n) {
  std::vector<bool> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = (mask >> i) & 1u;
  return v;
}

}  // namespace

std::optional<std::size_t> SupervisorModel::sensorIndex(const std::string& name) const {
  auto it = std::find(sensors_.begin(), sensors_.end(), name);
  if (it == sensors_.end()) return std::nullopt;
  return static_cast<std::size_t>(it - sensors_.begin());
}

std::optional<std::size_t> SupervisorModel::semanticIndex(const std::string& name) const {
  for (std::size_t i = 0; i < semantic_.size(); ++i)
    if (semantic_[i].name == name) return i;
  return std::nullopt;
}

std::size_t SupervisorModel::modeFor(const std::vector<bool>& usable) const {
  for (std::size_t m = 0; m < modes_.size(); ++m)
    if (modes_[m].condition.matches(usable)) return m;
  throw std::logic_error("no mode for validity vector " + vectorText(sensors_, usable));
}

bool SupervisorModel::positionAvailable(const std::vector<bool>& usable) const {
  for (const auto& group : position_) {
    if (std::all_of(group.begin(), group.end(), [&](std::size_t s) { return usable[s]; }))
      return true;
  }
  return false;
}

SupervisorModel SupervisorModel::loadFile(const std::string& path) {
  return fromNode(DataNode::loadFile(path));
}

SupervisorModel SupervisorModel::loadString(const std::string& text, const std::string& source) {
  return fromNode(DataNode::loadString(text, source));
}

SupervisorModel SupervisorModel::fromNode(const DataNode& root) {
  root.allowOnly({"sensors", "semantic_states", "position_sources", "motion_models", "modes"});
  SupervisorModel m;
  const DataNode sensors = root["sensors"];
  if (!sensors.isMap()) sensors.fail("must be a map of sensor name -> {hold_time}");
  for (const std::string& name : sensors.keys()) {
    const DataNode s = sensors[name];
    s.allowOnly({"hold_time"});
    const DataNode hold = s["hold_time"];
    if (hold.asDouble() < 0.0) hold.fail("hold time must be >= 0 s");
    m.sensors_.push_back(name);
    m.hold_.push_back(hold.asDouble());
  }
  if (m.sensors_.empty()) sensors.fail("at least one sensor is needed");
  if (m.sensors_.size() > 16) sensors.fail("at most 16 sensors (2^n vectors are checked)");
  const std::size_t n = m.sensors_.size();

  auto sensorList = [&](const DataNode& list) {
    std::vector<std::size_t> out;
    if (!list.isSequence()) list.fail("must be a list of sensor names");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const DataNode item = list.at(i);
      const auto idx = m.sensorIndex(item.asString());
      if (!idx) item.fail("unknown sensor (not declared in sensors)");
      if (std::find(out.begin(), out.end(), *idx) != out.end()) item.fail("sensor listed twice");
      out.push_back(*idx);
    }
    return out;
  };
  auto groupList = [&](const DataNode& list) {
    std::vector<std::vector<std::size_t>> out;
    if (!list.isSequence()) list.fail("must be a list of sensor groups (lists)");
    for (std::size_t i = 0; i < list.size(); ++i) {
      out.push_back(sensorList(list.at(i)));
      if (out.back().empty()) list.at(i).fail("a group must name at least one sensor");
    }
    return out;
  };

  const DataNode semantic = root["semantic_states"];
  if (!semantic.isMap()) semantic.fail("must be a map of state name -> {unavailable}");
  for (const std::string& name : semantic.keys()) {
    const DataNode st = semantic[name];
    st.allowOnly({"unavailable"});
    SemanticAvailability a{name, std::vector<bool>(n, false)};
    for (std::size_t s : sensorList(st["unavailable"])) a.unavailable[s] = true;
    m.semantic_.push_back(std::move(a));
  }
  if (m.semantic_.empty()) semantic.fail("at least one semantic state is needed");

  const DataNode position = root["position_sources"];
  m.position_ = groupList(position);
  if (m.position_.empty()) position.fail("at least one position source is needed");

  const DataNode motion = root["motion_models"];
  for (std::size_t i = 0, count = motion.size(1); i < count; ++i) {
    const DataNode md = motion.at(i);
    md.allowOnly({"name", "speed", "turn"});
    MotionModel mm;
    mm.name = md["name"].asString();
    for (const auto& other : m.motion_)
      if (other.name == mm.name) md["name"].fail("motion model name used twice");
    auto source = [&](const char* field, std::initializer_list<const char*> allowed) {
      const DataNode f = md[field];
      const std::string v = f.asString();
      std::string list;
      for (const char* a : allowed) {
        if (v == a) {
          if (v != "none") {
            const std::string& sensor = v;  // each source reads the sensor of its name
            const auto idx = m.sensorIndex(sensor);
            if (!idx) f.fail("source needs sensor '" + sensor + "', not declared in sensors");
            if (std::find(mm.sensors.begin(), mm.sensors.end(), *idx) == mm.sensors.end())
              mm.sensors.push_back(*idx);
          }
          return v;
        }
        list += (list.empty() ? "" : ", ") + std::string(a);
      }
      f.fail("unknown source (expected one of " + list + ")");
      return v;
    };
    mm.speed = source("speed", {"encoder", "gps", "none"});
    mm.turn = source("turn", {"gyro", "steering", "encoder", "none"});
    m.motion_.push_back(std::move(mm));
  }
  if (m.motion_.empty() || !m.motion_.back().sensors.empty())
    motion.fail(
        "the last motion model must need no sensor (speed: none, turn: none), so that "
        "every mode has one");

  const DataNode modes = root["modes"];
  for (std::size_t i = 0, count = modes.size(1); i < count; ++i) {
    const DataNode md = modes.at(i);
    md.allowOnly({"name", "all", "none", "any", "fuse", "gives"});
    SupervisorMode mode;
    mode.name = md["name"].asString();
    for (const auto& other : m.modes_)
      if (other.name == mode.name) md["name"].fail("mode name used twice");
    if (auto v = md.optional("all")) mode.condition.all = sensorList(*v);
    if (auto v = md.optional("none")) mode.condition.none = sensorList(*v);
    if (auto v = md.optional("any")) mode.condition.any = groupList(*v);
    mode.fuse = sensorList(md["fuse"]);
    const std::string gives = md["gives"].asString();
    if (gives == "pose")
      mode.gives = ModeGives::kPose;
    else if (gives == "position")
      mode.gives = ModeGives::kPosition;
    else if (gives == "none")
      mode.gives = ModeGives::kNone;
    else
      md["gives"].fail("must be pose, position or none");
    if (mode.gives == ModeGives::kNone && !mode.fuse.empty())
      md["fuse"].fail("a mode giving no position cannot fuse sensors");
    m.modes_.push_back(std::move(mode));
  }

  // Every validity vector must have a mode (first match in priority order), and the mode
  // gives no position exactly when no position source is usable.
  for (unsigned mask = 0; mask < (1u << n); ++mask) {
    const std::vector<bool> v = vectorOf(mask, n);
    std::optional<std::size_t> found;
    for (std::size_t k = 0; k < m.modes_.size() && !found; ++k)
      if (m.modes_[k].condition.matches(v)) found = k;
    if (!found) modes.fail("no mode covers validity vector " + vectorText(m.sensors_, v));
    const bool none = m.modes_[*found].gives == ModeGives::kNone;
    if (none == m.positionAvailable(v)) {
      modes.at(*found).fail("mode '" + m.modes_[*found].name + "' " +
                            (none ? "gives no position although a position source is valid"
                                  : "claims a position although no position source is valid") +
                            " for validity vector " + vectorText(m.sensors_, v));
    }
    // A mode claiming a pose predicts with a speed and a turn-rate source it fuses.
    const SupervisorMode& mode = m.modes_[*found];
    const MotionModel& mm = m.motion_[m.motionModelFor(m.fusedMask(mode, v))];
    if (mode.gives == ModeGives::kPose && (mm.speed == "none" || mm.turn == "none"))
      modes.at(*found).fail("mode '" + mode.name + "' claims a pose but its motion model is '" +
                            mm.name + "' (speed " + mm.speed + ", turn " + mm.turn +
                            ") for validity vector " + vectorText(m.sensors_, v));
  }
  return m;
}

std::vector<bool> SupervisorModel::fusedMask(const SupervisorMode& mode,
                                             const std::vector<bool>& usable) const {
  std::vector<bool> fused(sensors_.size(), false);
  for (std::size_t s : mode.fuse) fused[s] = usable[s];
  return fused;
}

std::size_t SupervisorModel::motionModelFor(const std::vector<bool>& fused) const {
  for (std::size_t k = 0; k < motion_.size(); ++k) {
    bool ok = true;
    for (std::size_t s : motion_[k].sensors) ok = ok && s < fused.size() && fused[s];
    if (ok) return k;
  }
  return motion_.size() - 1;  // validated: needs no sensor
}

Supervisor::Supervisor(SupervisorModel model, const std::string& initial_semantic, double time)
    : model_(std::make_shared<const SupervisorModel>(std::move(model))),
      time_(time),
      valid_(model_->sensors().size(), true),
      h0_since_(model_->sensors().size()),
      excluded_at_(model_->sensors().size()) {
  const auto sem = model_->semanticIndex(initial_semantic);
  if (!sem) throw std::invalid_argument("unknown semantic state '" + initial_semantic + "'");
  semantic_ = *sem;
  mode_ = model_->modeFor(usable());
}

std::vector<bool> Supervisor::usable() const {
  std::vector<bool> u(valid_);
  const auto& unavailable = model_->semanticStates()[semantic_].unavailable;
  for (std::size_t i = 0; i < u.size(); ++i) u[i] = u[i] && !unavailable[i];
  return u;
}

std::vector<bool> Supervisor::fusedMask() const { return model_->fusedMask(modeData(), usable()); }

std::vector<std::string> Supervisor::fusedSensors() const {
  const std::vector<bool> fused = fusedMask();
  std::vector<std::string> out;
  for (std::size_t s : modeData().fuse)
    if (fused[s]) out.push_back(model_->sensors()[s]);
  return out;
}

const MotionModel& Supervisor::motionModel() const {
  return model_->motionModels()[model_->motionModelFor(fusedMask())];
}

std::vector<std::string> Supervisor::residualSensors() const {
  const std::vector<bool> u = usable();
  std::vector<std::string> out;
  for (std::size_t i = 0; i < u.size(); ++i)
    if (u[i]) out.push_back(model_->sensors()[i]);
  return out;
}

const std::string& Supervisor::update(double time, const std::string& semantic,
                                      const std::vector<SensorDecision>& events) {
  if (!(time >= time_))
    throw std::invalid_argument("supervisor time went backwards: " + std::to_string(time) + " < " +
                                std::to_string(time_));
  const auto sem = model_->semanticIndex(semantic);
  if (!sem) throw std::invalid_argument("unknown semantic state '" + semantic + "'");
  std::vector<std::size_t> idx;
  for (const auto& e : events) {
    const auto i = model_->sensorIndex(e.sensor);
    if (!i) throw std::invalid_argument("unknown sensor '" + e.sensor + "' in event");
    idx.push_back(*i);
  }
  time_ = time;
  std::string reason;
  auto addReason = [&](const std::string& r) { reason += (reason.empty() ? "" : "; ") + r; };
  if (*sem != semantic_)
    addReason("semantic " + model_->semanticStates()[semantic_].name + " -> " + semantic);
  semantic_ = *sem;

  ambiguous_ = false;
  // H1 first (an H1 and an H0 for the same sensor at the same instant: the fault wins).
  for (std::size_t k = 0; k < events.size(); ++k) {
    if (events[k].decision != Hypothesis::kH1) continue;
    const std::size_t s = idx[k];
    if (events[k].isolated) {
      if (valid_[s]) {
        valid_[s] = false;
        excluded_at_[s] = time;
        addReason("exclude " + events[k].sensor + " (isolated H1)");
      }
      h0_since_[s].reset();
    } else {
      ambiguous_ = true;
      if (!valid_[s]) h0_since_[s].reset();
    }
  }
  if (ambiguous_) {
    std::string group;
    for (std::size_t k = 0; k < events.size(); ++k)
      if (events[k].decision == Hypothesis::kH1 && !events[k].isolated)
        group += (group.empty() ? "" : "+") + events[k].sensor;
    addReason("ambiguous H1 group " + group + " (nothing excluded)");
  }
  for (std::size_t k = 0; k < events.size(); ++k) {
    if (events[k].decision != Hypothesis::kH0) continue;
    const std::size_t s = idx[k];
    if (valid_[s]) continue;
    bool h1_now = false;
    for (std::size_t j = 0; j < events.size(); ++j)
      h1_now = h1_now || (idx[j] == s && events[j].decision == Hypothesis::kH1);
    if (h1_now) continue;
    if (!h0_since_[s]) h0_since_[s] = time;
    if (time - *h0_since_[s] >= model_->holdTimes()[s]) {
      valid_[s] = true;
      h0_since_[s].reset();
      addReason("reinclude " + events[k].sensor + " (H0 held " +
                std::to_string(model_->holdTimes()[s]) + " s)");
    }
  }
  const std::size_t next = model_->modeFor(usable());
  if (next != mode_) {
    history_.push_back({time, model_->modes()[mode_].name, model_->modes()[next].name,
                        reason.empty() ? "validity change" : reason});
    mode_ = next;
  }
  return mode();
}

}  // namespace orchard_localisation
