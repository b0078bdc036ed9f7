#include "orchard_localisation/residuals.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "names.hpp"
#include "orchard_common/data_file.hpp"
#include "orchard_localisation/structural_analysis.hpp"

namespace orchard_localisation {

using orchard_common::DataNode;

namespace {

struct KindName {
  ResidualKind kind;
  const char* name;
};
constexpr KindName kKinds[] = {
    {ResidualKind::kSequential, "sequential"},
    {ResidualKind::kGpsInnovation, "gps_innovation"},
    {ResidualKind::kLateralGpsLaser, "lateral_gps_laser"},
    {ResidualKind::kRowInnovation, "row_innovation"},
    {ResidualKind::kAlongGpsLaser, "along_gps_laser"},
};

using names::contains;
using names::joined;

// The constraint model's sensor name -> the supervisor's (laser -> laser_rows by default).
std::string mapSensor(const std::vector<std::pair<std::string, std::string>>& map,
                      const std::string& s) {
  for (const auto& [from, to] : map)
    if (from == s) return to;
  return s;
}

ResidualSpec parseResidual(const DataNode& n, const ConstraintModel& model,
                           const BipartiteGraph& graph,
                           const std::vector<std::pair<std::string, std::string>>& sensor_map,
                           const std::vector<std::string>& columns) {
  for (const char* f : {"weak", "weak_reason"})
    if (n.has(f))
      n[f].fail(
          "signatures are derived from the design faults (signature_design), not written by "
          "hand");
  n.allowOnly({"name", "kind", "constraints", "residual_equation", "component", "semantic_states",
               "rate", "window", "min_speed", "normalisation", "test", "description"});
  ResidualSpec r;
  r.name = n["name"].asString();
  r.source = n.file() + ":" + std::to_string(n.line());
  const auto kind = residualKindFromString(n["kind"].asString());
  if (!kind) {
    std::vector<std::string> names;
    for (const auto& k : kKinds) names.emplace_back(k.name);
    n["kind"].fail("unknown residual kind (expected one of " + joined(names) + ")");
  }
  r.kind = *kind;

  // Constraint set: known names, structurally overdetermined, every constraint in M+.
  const DataNode cs = n["constraints"];
  r.constraints = cs.asStrings();
  if (r.constraints.empty()) cs.fail("empty constraint set");
  std::vector<int> subset;
  for (std::size_t i = 0; i < r.constraints.size(); ++i) {
    const auto it = std::find(graph.constraints.begin(), graph.constraints.end(), r.constraints[i]);
    if (it == graph.constraints.end())
      cs.at(i).fail("unknown constraint (not in the constraint model " + model.source() + ")");
    const int idx = static_cast<int>(it - graph.constraints.begin());
    if (std::find(subset.begin(), subset.end(), idx) != subset.end())
      cs.at(i).fail("constraint listed twice");
    subset.push_back(idx);
  }
  const DmDecomposition dm = dulmageMendelsohn(graph, subset);
  if (dm.redundancy() < 1)
    cs.fail(
        "constraint set is not structurally overdetermined in the constraint model "
        "(redundancy " +
        std::to_string(dm.redundancy()) + "): no residual can be computed from it");
  for (std::size_t i = 0; i < subset.size(); ++i)
    if (std::find(dm.over_constraints.begin(), dm.over_constraints.end(), subset[i]) ==
        dm.over_constraints.end())
      cs.at(i).fail(
          "constraint takes no part in the redundancy of the set (not in its over-determined "
          "part)");

  if (r.kind == ResidualKind::kSequential) {
    // The generic generator's plan: a minimal set (an MSO), solved along a matching.
    const std::string eq = n.optional("residual_equation") ? n["residual_equation"].asString() : "";
    try {
      r.plan = planResidual(model, tractorEquations(), r.constraints, eq);
    } catch (const PlanError& e) {
      (n.optional("residual_equation") ? n["residual_equation"] : cs)
          .fail(std::string("no residual generator for this set: ") + e.what());
    }
    if (auto comp = n.optional("component")) {
      const std::string c = comp->asString();
      if (c == "value")
        r.component = ResidualComponent::kValue;
      else if (c == "along_motion")
        r.component = ResidualComponent::kAlongMotion;
      else
        comp->fail("unknown component (expected value or along_motion)");
    }
  } else {
    for (const char* f : {"residual_equation", "component"})
      if (n.has(f)) n[f].fail("only a sequential residual has this field");
  }

  // Sensors needed: those of the measurement constraints.
  for (const auto& c : model.constraints())
    if (contains(r.constraints, c.name) && !c.sensor.empty()) {
      const std::string s = mapSensor(sensor_map, c.sensor);
      if (!contains(r.sensors, s)) r.sensors.push_back(s);
    }
  for (const auto& s : r.sensors)
    if (!contains(columns, s))
      cs.fail("sensor " + s + " of the set is not one of the sensors: [" + joined(columns) + "]");

  r.signature = r.sensors;  // structural until deriveSignatures()
  if (!r.plan) {
    try {
      r.design_plan = planResidual(model, tractorEquations(), r.constraints);
    } catch (const PlanError&) {
      // No generic plan (the laser's constraints have no equation): structural signature.
    }
  }

  // Semantic states where it exists: declared, and no constraint of the set dropped there.
  const DataNode ss = n["semantic_states"];
  r.semantic_states = ss.asStrings();
  if (r.semantic_states.empty()) ss.fail("empty list of semantic states");
  for (std::size_t i = 0; i < r.semantic_states.size(); ++i) {
    const auto& st = r.semantic_states[i];
    if (!contains(model.semanticStates(), st))
      ss.at(i).fail("unknown semantic state (model states: " + joined(model.semanticStates()) +
                    ")");
    for (const auto& c : model.constraints())
      if (contains(r.constraints, c.name) && contains(c.dropped_in, st))
        ss.at(i).fail("constraint " + c.name + " of the set is dropped in this state");
  }

  r.rate = n["rate"].asDouble(1e-3, 1e4);
  r.window = n.optional("window") ? n["window"].asDouble(1e-3, 60.0) : 1.0 / r.rate;
  if (r.window * r.rate > 1.0 + 1e-9)
    n["window"].fail("window longer than the sample period 1/rate = " +
                     std::to_string(1.0 / r.rate) + " s: samples would overlap (not white)");
  r.min_speed = n.optional("min_speed") ? n["min_speed"].asDouble(0.0, 10.0) : 0.0;
  if (auto nn = n.optional("normalisation")) {
    nn->allowOnly({"sigma", "sigma_rel", "sigma_steer", "gps_factor"});
    r.normalisation.sigma = nn->get("sigma", 0.0);
    r.normalisation.sigma_rel = nn->get("sigma_rel", 0.0);
    r.normalisation.sigma_steer = nn->get("sigma_steer", 0.0);
    r.normalisation.gps_factor = nn->get("gps_factor", 0.0);
    for (const char* f : {"sigma", "sigma_rel", "sigma_steer", "gps_factor"})
      if (nn->has(f)) (*nn)[f].asDouble(0.0, 1e3);
    const bool nis_kind =
        r.kind == ResidualKind::kGpsInnovation || r.kind == ResidualKind::kRowInnovation;
    if (!nis_kind && !(r.normalisation.sigma > 0.0))
      nn->fail("a scalar residual needs sigma > 0 (its constant noise)");
  } else if (r.kind != ResidualKind::kGpsInnovation && r.kind != ResidualKind::kRowInnovation) {
    n.fail("a scalar residual needs a normalisation (sigma > 0)");
  }

  const DataNode t = n["test"];
  t.allowOnly({"type", "change", "false_alarm_interval", "window", "dof", "single_sample",
               "hysteresis", "hold", "cap"});
  const std::string type = t["type"].asString();
  if (type == "cusum")
    r.test = TestKind::kCusum;
  else if (type == "glr")
    r.test = TestKind::kGlr;
  else if (type == "chi_square")
    r.test = TestKind::kChiSquare;
  else
    t["type"].fail("unknown test (expected cusum, glr or chi_square)");
  const bool nis = r.kind == ResidualKind::kGpsInnovation || r.kind == ResidualKind::kRowInnovation;
  if (nis != (r.test == TestKind::kChiSquare))
    t["type"].fail(nis ? "an innovation (NIS) residual needs the chi_square test"
                       : "a scalar residual needs cusum or glr");
  r.false_alarm_interval = t["false_alarm_interval"].asDouble(1.0, 1e12);
  const double arl0 = arlFromTime(r.rate, r.false_alarm_interval);
  r.hysteresis = t.optional("hysteresis") ? t["hysteresis"].asDouble(0.0, 0.99) : 0.5;
  r.hold = t.optional("hold") ? t["hold"].asDouble(0.0, 600.0) : 0.5;
  r.cap = t.optional("cap") ? t["cap"].asDouble(0.0, 100.0) : 2.0;
  if (r.cap != 0.0 && r.cap < 1.0) t["cap"].fail("cap must be 0 (none) or >= 1 (x threshold)");
  try {
    switch (r.test) {
      case TestKind::kCusum:
        r.change = t["change"].asDouble(1e-3, 100.0);
        r.threshold = cusumThreshold(r.change, arl0, true);
        break;
      case TestKind::kGlr:
        r.glr_window = static_cast<int>(t.optional("window") ? t["window"].asInt(1, 100000) : 20);
        r.threshold = glrThreshold(r.glr_window, arl0);
        break;
      case TestKind::kChiSquare:
        r.change = t["change"].asDouble(1.0 + 1e-6, 1e6);
        r.dof = static_cast<int>(t.optional("dof") ? t["dof"].asInt(1, 10) : 2);
        r.single_sample = t.optional("single_sample") ? t["single_sample"].asBool() : false;
        // Both parts share the false-alarm budget: each designed for twice the interval.
        r.threshold = chiSquareCusumThreshold(r.dof, r.change, r.single_sample ? 2.0 * arl0 : arl0);
        if (r.single_sample) r.single_threshold = chiSquareThreshold(r.dof, 2.0 * arl0);
        break;
    }
  } catch (const std::invalid_argument& e) {
    t.fail(std::string("test parameters give no threshold: ") + e.what());
  }
  return r;
}

}  // namespace

std::string toString(ResidualKind k) {
  for (const auto& e : kKinds)
    if (e.kind == k) return e.name;
  return "unknown";
}

std::optional<ResidualKind> residualKindFromString(const std::string& s) {
  for (const auto& e : kKinds)
    if (s == e.name) return e.kind;
  return std::nullopt;
}

std::string toString(TestKind k) {
  switch (k) {
    case TestKind::kCusum:
      return "cusum";
    case TestKind::kGlr:
      return "glr";
    case TestKind::kChiSquare:
      return "chi_square";
  }
  return "unknown";
}

double Normalisation::stddev(double magnitude, double steering, double sigma_gps) const {
  const double m = std::abs(magnitude);
  const double a = sigma_rel * m, b = sigma_steer * std::abs(steering) * m;
  const double g = std::isfinite(sigma_gps) ? gps_factor * sigma_gps : 0.0;
  return std::sqrt(sigma * sigma + a * a + b * b + g * g);
}

// ------------------------------------------------------------------------ ResidualTest

ResidualTest::ResidualTest(const ResidualSpec& s) : kind_(s.test) {
  const int hold = std::max(1, static_cast<int>(std::lround(s.hold * s.rate)));
  switch (s.test) {
    case TestKind::kCusum: {
      CusumParams p;
      p.mu1 = s.change;
      p.threshold = s.threshold;
      p.two_sided = true;
      p.statistic_cap = s.cap * s.threshold;
      p.hysteresis = {s.hysteresis * s.threshold, hold};
      cusum_.emplace(p);
      break;
    }
    case TestKind::kGlr: {
      GlrParams p;
      p.window = s.glr_window;
      p.threshold = s.threshold;
      p.hysteresis = {s.hysteresis * s.threshold, hold};
      glr_.emplace(p);
      break;
    }
    case TestKind::kChiSquare: {
      ChiSquareParams p;
      p.dof = s.dof;
      p.lambda = s.change;
      p.threshold = s.threshold;
      p.single_threshold = s.single_threshold;
      p.statistic_cap = s.cap * s.threshold;
      p.hysteresis = {s.hysteresis * s.threshold, hold};
      chi_.emplace(p);
      break;
    }
  }
}

TestDecision ResidualTest::update(double sample) {
  if (cusum_) return cusum_->update(sample);
  if (glr_) return glr_->update(sample);
  return chi_->update(sample);
}

void ResidualTest::reset() {
  if (cusum_) cusum_->reset();
  if (glr_) glr_->reset();
  if (chi_) chi_->reset();
}

const TestDecision& ResidualTest::last() const {
  if (cusum_) return cusum_->last();
  if (glr_) return glr_->last();
  return chi_->last();
}

// ------------------------------------------------------------------------ ResidualModel

namespace {
ResidualModel residualModelFromNode(const DataNode& root, const std::string& source,
                                    const ConstraintModel& model,
                                    const std::vector<std::string>& supervisor_sensors);
}

ResidualModel ResidualModel::loadFile(const std::string& path, const ConstraintModel& model,
                                      const std::vector<std::string>& supervisor_sensors) {
  return residualModelFromNode(DataNode::loadFile(path), path, model, supervisor_sensors);
}

ResidualModel ResidualModel::loadString(const std::string& text, const std::string& source,
                                        const ConstraintModel& model,
                                        const std::vector<std::string>& supervisor_sensors) {
  return residualModelFromNode(DataNode::loadString(text, source), source, model,
                               supervisor_sensors);
}

namespace {
ResidualModel residualModelFromNode(const DataNode& root, const std::string& source,
                                    const ConstraintModel& model,
                                    const std::vector<std::string>& supervisor_sensors) {
  root.allowOnly(
      {"sensors", "model_sensors", "isolation", "data_timeouts", "signature_design", "residuals"});
  ResidualModel m;
  m.source = source;
  const DataNode sn = root["sensors"];
  m.sensors = sn.asStrings();
  for (std::size_t i = 0; i < m.sensors.size(); ++i) {
    if (!contains(supervisor_sensors, m.sensors[i]))
      sn.at(i).fail("not a sensor of the supervisor automaton [" + joined(supervisor_sensors) +
                    "]");
    if (std::count(m.sensors.begin(), m.sensors.end(), m.sensors[i]) > 1)
      sn.at(i).fail("sensor listed twice");
  }
  std::vector<std::pair<std::string, std::string>> sensor_map;
  if (auto ms = root.optional("model_sensors")) {
    for (const auto& k : ms->keys()) {
      if (!contains(model.sensors(), k))
        (*ms)[k].fail("not a sensor of the constraint model [" + joined(model.sensors()) + "]");
      const std::string to = (*ms)[k].asString();
      if (!contains(m.sensors, to)) (*ms)[k].fail("not one of sensors [" + joined(m.sensors) + "]");
      sensor_map.emplace_back(k, to);
    }
  }
  for (const auto& ms : model.sensors())
    m.model_sensors.emplace_back(ms, mapSensor(sensor_map, ms));
  if (auto iso = root.optional("isolation")) {
    iso->allowOnly({"confirm_time"});
    m.confirm_time =
        iso->optional("confirm_time") ? (*iso)["confirm_time"].asDouble(0.0, 60.0) : m.confirm_time;
  }
  if (auto dt = root.optional("data_timeouts")) {
    for (const auto& k : dt->keys()) {
      if (!contains(m.sensors, k)) (*dt)[k].fail("not one of sensors [" + joined(m.sensors) + "]");
      m.data_timeouts.emplace_back(k, (*dt)[k].asDouble(1e-3, 600.0));
    }
  }
  // The sensors' known variables (of their measurement constraints with an equation).
  for (const auto& c : model.constraints()) {
    if (c.sensor.empty() || c.equation.empty()) continue;
    const std::string s = mapSensor(sensor_map, c.sensor);
    for (const auto& v : c.variables)
      if (!model.isUnknown(v)) {
        m.sensor_knowns.emplace_back(s, v);
        break;
      }
  }
  {
    const DataNode d = root["signature_design"];
    d.allowOnly({"gps_sigma", "faults", "drives"});
    m.design.gps_sigma = d["gps_sigma"].asDouble(1e-4, 100.0);
    const DataNode f = d["faults"];
    using Shape = SignatureDesign::Fault::Shape;
    const std::vector<std::pair<std::string, Shape>> shapes = {
        {"offset", Shape::kOffset}, {"scale", Shape::kScale}, {"ramp", Shape::kRamp}};
    for (const auto& k : f.keys()) {
      if (!contains(m.sensors, k)) f[k].fail("not one of sensors [" + joined(m.sensors) + "]");
      // One mode ({offset: x}) or a list of them, in the order of preference.
      std::vector<DataNode> entries;
      if (f[k].isSequence())
        for (std::size_t i = 0; i < f[k].size(1); ++i) entries.push_back(f[k].at(i));
      else
        entries.push_back(f[k]);
      std::set<std::string> seen;
      for (const auto& e : entries) {
        e.allowOnly({"offset", "scale", "ramp"});
        SignatureDesign::Fault fault;
        fault.sensor = k;
        std::size_t given = 0;
        for (const auto& [key, shape] : shapes)
          if (e.has(key)) {
            ++given;
            fault.name = key;
            fault.shape = shape;
          }
        if (given != 1)
          e.fail("give exactly one of offset (+ size), scale (x (1 + size)) or ramp (+ size x t)");
        if (!seen.insert(fault.name).second)
          e.fail("a second " + fault.name + " mode of " + k + ": one design fault per mode");
        fault.size = e[fault.name].asDouble(1e-9, 1e3);
        m.design.faults.push_back(fault);
      }
    }
    const DataNode dr = d["drives"];
    for (std::size_t i = 0; i < dr.size(1); ++i) {
      dr.at(i).allowOnly({"name", "speed", "steering"});
      SignatureDesign::Point p;
      p.name = dr.at(i)["name"].asString();
      p.speed = dr.at(i)["speed"].asDouble(0.01, 20.0);
      p.steering = dr.at(i)["steering"].asDouble(-1.2, 1.2);
      m.design.points.push_back(p);
    }
  }
  const BipartiteGraph graph = BipartiteGraph::fromModel(model);
  const DataNode rs = root["residuals"];
  const std::size_t n = rs.size(1);
  for (std::size_t i = 0; i < n; ++i) {
    ResidualSpec r = parseResidual(rs.at(i), model, graph, sensor_map, m.sensors);
    if (m.residualIndex(r.name).has_value()) rs.at(i)["name"].fail("duplicate residual name");
    m.residuals.push_back(std::move(r));
  }
  // residuals x sensors: the signature, and the sensors each residual reads.
  m.rebuildMatrices();
  return m;
}
}  // namespace

void ResidualModel::rebuildMatrices() {
  auto matrix = [this](std::vector<std::string> ResidualSpec::*column) {
    FaultSignatureMatrix out;
    out.faults = sensors;
    for (const auto& r : residuals) {
      out.residuals.push_back(r.name);
      std::vector<bool> row(sensors.size(), false);
      for (std::size_t f = 0; f < sensors.size(); ++f) row[f] = contains(r.*column, sensors[f]);
      out.incidence.push_back(row);
    }
    return out;
  };
  signatures = matrix(&ResidualSpec::signature);
  signatures.validate();
  reads = matrix(&ResidualSpec::sensors);
}

std::optional<std::size_t> ResidualModel::residualIndex(const std::string& name) const {
  for (std::size_t i = 0; i < residuals.size(); ++i)
    if (residuals[i].name == name) return i;
  return std::nullopt;
}

std::optional<std::size_t> ResidualModel::sensorIndex(const std::string& name) const {
  for (std::size_t i = 0; i < sensors.size(); ++i)
    if (sensors[i] == name) return i;
  return std::nullopt;
}

bool ResidualModel::exists(std::size_t residual, const std::string& semantic,
                           const std::vector<std::string>& present) const {
  const ResidualSpec& r = residuals.at(residual);
  if (!contains(r.semantic_states, semantic)) return false;
  for (const auto& s : r.sensors)
    if (!contains(present, s)) return false;
  return true;
}

// ------------------------------------------------------------------------ isolation

namespace {
// Groups of `items` with equal keys, in first-appearance order.
std::vector<std::vector<std::string>> groups(const std::vector<std::string>& items,
                                             const std::vector<std::vector<bool>>& keys) {
  std::vector<std::vector<std::string>> out;
  std::vector<std::vector<bool>> seen;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const auto it = std::find(seen.begin(), seen.end(), keys[i]);
    if (it == seen.end()) {
      seen.push_back(keys[i]);
      out.push_back({items[i]});
    } else {
      out[static_cast<std::size_t>(it - seen.begin())].push_back(items[i]);
    }
  }
  for (auto& g : out) std::sort(g.begin(), g.end());
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

VariantIsolability isolabilityOf(const ResidualModel& rm, const ConstraintModel& model,
                                 const std::vector<std::string>& present,
                                 const std::string& semantic) {
  VariantIsolability v;
  v.present = present;
  v.semantic = semantic;
  std::vector<std::string> model_present;
  for (const auto& [ms, ss] : rm.model_sensors)
    if (contains(present, ss)) model_present.push_back(ms);
  const StructuralAnalysisResult sa = analyse(model.variant(model_present, semantic));
  // Structural key of a sensor: the MSO sets containing one of its constraints.
  std::vector<std::vector<bool>> skeys, rkeys;
  std::vector<std::string> detectable;
  for (std::size_t j = 0; j < rm.residuals.size(); ++j)
    if (rm.exists(j, semantic, present)) v.active.push_back(rm.residuals[j].name);
  for (const auto& s : present) {
    std::vector<std::string> cs;
    for (const auto& c : model.constraints())
      for (const auto& [ms, ss] : rm.model_sensors)
        if (ss == s && c.sensor == ms) cs.push_back(c.name);
    std::vector<bool> key;
    bool any = false;
    for (const auto& mso : sa.mso_sets) {
      bool in = false;
      for (const auto& c : cs) in = in || contains(mso, c);
      key.push_back(in);
      any = any || in;
    }
    std::vector<bool> rkey;
    bool rany = false;
    const auto f = rm.sensorIndex(s);
    for (std::size_t j = 0; j < rm.residuals.size(); ++j) {
      const bool in =
          f && contains(v.active, rm.residuals[j].name) && rm.signatures.incidence[j][*f];
      rkey.push_back(in);
      rany = rany || in;
    }
    if (!rany) v.undetectable.push_back(s);
    if (!any) continue;  // structurally undetectable: in no class
    detectable.push_back(s);
    skeys.push_back(key);
    rkeys.push_back(rkey);
  }
  v.structural_classes = groups(detectable, skeys);
  v.residual_classes = groups(detectable, rkeys);
  bool seen_all = true;
  for (const auto& s : detectable) seen_all = seen_all && !contains(v.undetectable, s);
  v.complete = seen_all && v.structural_classes == v.residual_classes;
  return v;
}

bool readsAnExcludedSensor(const FaultSignatureMatrix& reads, std::size_t residual,
                           const std::vector<bool>& excluded, std::optional<std::size_t> except) {
  for (std::size_t f = 0; f < excluded.size() && f < reads.faults.size(); ++f)
    if (excluded[f] && f != except && reads.incidence.at(residual)[f]) return true;
  return false;
}

CoverDiagnosis isolateByCover(const FaultSignatureMatrix& m, const std::vector<bool>& alarms,
                              const std::vector<bool>& active, const std::vector<bool>& excluded,
                              const FaultSignatureMatrix* reads,
                              const std::vector<FaultMode>* modes) {
  m.validate();
  if (reads && (reads->incidence.size() != m.incidence.size() || reads->faults != m.faults))
    throw std::invalid_argument("isolateByCover: `reads` does not match the signature matrix");
  const std::size_t nr = m.residuals.size(), nf = m.faults.size();
  if (alarms.size() != nr || active.size() != nr || excluded.size() != nf)
    throw std::invalid_argument("isolateByCover: sizes (alarms " + std::to_string(alarms.size()) +
                                ", active " + std::to_string(active.size()) + ", excluded " +
                                std::to_string(excluded.size()) + ") do not match the matrix (" +
                                std::to_string(nr) + " x " + std::to_string(nf) + ")");
  // The modes as (sensor column, rank, residuals); without modes, the columns.
  struct Mode {
    std::size_t fault, rank;
    const std::vector<bool>* residuals;
  };
  std::vector<std::vector<bool>> columns;  // without modes: the columns are the modes
  std::vector<Mode> ms;
  if (modes) {
    for (const auto& md : *modes) {
      std::size_t f = 0;
      while (f < nf && m.faults[f] != md.sensor) ++f;
      if (f == nf || md.residuals.size() != nr)
        throw std::invalid_argument("isolateByCover: mode '" + md.name + "' of '" + md.sensor +
                                    "' does not match the signature matrix");
      ms.push_back({f, md.rank, &md.residuals});
    }
  } else {
    columns.reserve(nf);
    for (std::size_t f = 0; f < nf; ++f) {
      columns.push_back(m.column(f));
      ms.push_back({f, 0, &columns.back()});
    }
  }
  CoverDiagnosis out;
  out.effective_alarms.assign(nr, false);
  for (std::size_t j = 0; j < nr; ++j)
    out.effective_alarms[j] =
        alarms[j] && active[j] && !readsAnExcludedSensor(reads ? *reads : m, j, excluded);
  bool any = false;
  for (bool a : out.effective_alarms) any = any || a;
  out.diagnosis.detected = any;
  if (!any) return out;
  // Per sensor, its best covering mode: (active residuals of the mode not in alarm, rank).
  using Score = std::pair<std::size_t, std::size_t>;
  std::vector<std::optional<Score>> best(nf);
  for (const auto& md : ms) {
    if (excluded[md.fault]) continue;
    bool covers = true;
    std::size_t silent = 0;
    for (std::size_t j = 0; j < nr; ++j) {
      if (out.effective_alarms[j] && !(*md.residuals)[j]) covers = false;
      if (active[j] && (*md.residuals)[j] && !out.effective_alarms[j]) ++silent;
    }
    const Score sc{silent, md.rank};
    if (covers && (!best[md.fault] || sc < *best[md.fault])) best[md.fault] = sc;
  }
  std::vector<std::pair<Score, std::size_t>> scored;
  for (std::size_t f = 0; f < nf; ++f)
    if (best[f]) scored.emplace_back(*best[f], f);
  std::sort(scored.begin(), scored.end());
  for (const auto& sf : scored) out.diagnosis.candidates.push_back({sf.second});
  out.diagnosis.consistent = !scored.empty();
  out.diagnosis.single_fault = !scored.empty();
  if (scored.size() == 1 || (scored.size() > 1 && scored[0].first < scored[1].first))
    out.best = scored[0].second;
  return out;
}

// ------------------------------------------------------------------------ maths

std::pair<double, double> testedComponent(const GeneratorSample& s, ResidualComponent c) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (c == ResidualComponent::kValue || s.residual.size() < 2 || s.predicted.size() < 2)
    return {s.residual.size() ? s.residual(0) : nan,
            s.predicted.size() ? std::abs(s.predicted(0)) : nan};
  const double len = s.predicted.norm();
  if (!(len > 1e-9)) return {nan, 0.0};
  return {s.residual.dot(s.predicted) / len, len};
}

double steeringTurnRate(double v, double theta, double wheelbase) {
  return v * std::tan(theta) / wheelbase;
}

double wheelTurnRate(double d_left, double d_right, double track, double dt) {
  return (d_right - d_left) / (track * dt);
}

double lineOffset(const Eigen::Vector2d& p, const Eigen::Vector2d& p0, const Eigen::Vector2d& d) {
  const Eigen::Vector2d u = d.normalized();
  const Eigen::Vector2d q = p - p0;
  return u.x() * q.y() - u.y() * q.x();
}

}  // namespace orchard_localisation
