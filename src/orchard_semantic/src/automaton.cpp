#include "orchard_semantic/automaton.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "orchard_common/data_file.hpp"

namespace orchard_semantic {

using orchard_common::DataNode;

namespace {
constexpr double kSumTolerance = 1e-6;  // SPEC: sum over (z', w) = 1 for every (z, v)

std::string stateText(int z) {
  return std::to_string(z) + " (" + stateNames()[static_cast<std::size_t>(z - 1)] + ")";
}

std::size_t argmax(const std::vector<double>& p) {
  return static_cast<std::size_t>(std::max_element(p.begin(), p.end()) - p.begin());
}

bool normalise(std::vector<double>& p) {
  double s = 0.0;
  for (double x : p) s += x;
  if (!(s > 0.0) || !std::isfinite(s)) return false;
  for (double& x : p) x /= s;
  return true;
}
}  // namespace

const std::vector<std::string>& stateNames() {
  static const std::vector<std::string> names{"open_field", "headland", "dense_trees",
                                              "sparse_trees", "end_of_row"};
  return names;
}

int stateFromName(const std::string& name) {
  const auto& n = stateNames();
  const auto it = std::find(n.begin(), n.end(), name);
  return it == n.end() ? 0 : static_cast<int>(it - n.begin()) + 1;
}

Automaton::Automaton(int inputs, int outputs, const std::vector<BehaviourEntry>& entries,
                     std::vector<double> initial)
    : inputs_(inputs), outputs_(outputs), initial_(std::move(initial)) {
  if (inputs_ < 1 || outputs_ < 1) {
    throw std::invalid_argument("Automaton: inputs and outputs must be >= 1 (got " +
                                std::to_string(inputs_) + ", " + std::to_string(outputs_) + ")");
  }
  if (initial_.size() != static_cast<std::size_t>(kNumStates)) {
    throw std::invalid_argument("Automaton: P(z0) must have 5 values, got " +
                                std::to_string(initial_.size()));
  }
  double s0 = 0.0;
  for (double p : initial_) {
    if (!(p >= 0.0 && p <= 1.0)) {
      throw std::invalid_argument("Automaton: P(z0) value " + std::to_string(p) + " not in [0, 1]");
    }
    s0 += p;
  }
  if (std::abs(s0 - 1.0) > kSumTolerance) {
    throw std::invalid_argument("Automaton: P(z0) sums to " + std::to_string(s0) + ", not 1");
  }
  const std::size_t nrows = static_cast<std::size_t>(kNumStates * inputs_);
  rows_.assign(nrows, {});
  transition_.assign(nrows, std::vector<double>(kNumStates, 0.0));
  std::vector<double> sums(nrows, 0.0);
  std::set<std::tuple<int, int, int, int>> seen;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const BehaviourEntry& e = entries[i];
    const std::string where = "Automaton: entry " + std::to_string(i) + ": ";
    if (e.z < 1 || e.z > kNumStates || e.z_next < 1 || e.z_next > kNumStates) {
      throw std::invalid_argument(where + "state out of 1..5");
    }
    if (e.v < 0 || e.v >= inputs_) throw std::invalid_argument(where + "input out of range");
    if (e.w < 0 || e.w >= outputs_) throw std::invalid_argument(where + "output out of range");
    if (!(e.p >= 0.0 && e.p <= 1.0)) {
      throw std::invalid_argument(where + "probability " + std::to_string(e.p) + " not in [0, 1]");
    }
    if (!seen.insert({e.z, e.v, e.z_next, e.w}).second) {
      throw std::invalid_argument(where + "duplicate (z, v, z', w)");
    }
    if (e.p == 0.0) continue;  // sparse: zeros are not stored
    rows_[row(e.z, e.v)][e.w].emplace_back(e.z_next, e.p);
    transition_[row(e.z, e.v)][static_cast<std::size_t>(e.z_next - 1)] += e.p;
    sums[row(e.z, e.v)] += e.p;
    ++count_;
  }
  for (int z = 1; z <= kNumStates; ++z) {
    for (int v = 0; v < inputs_; ++v) {
      const double s = sums[row(z, v)];
      if (std::abs(s - 1.0) > kSumTolerance) {
        throw std::invalid_argument("Automaton: sum over (z', w) of L(. | z = " + stateText(z) +
                                    ", v = " + std::to_string(v) + ") is " + std::to_string(s) +
                                    ", not 1");
      }
    }
  }
  for (auto& r : rows_) {
    for (auto& kv : r) std::sort(kv.second.begin(), kv.second.end());
  }
}

std::vector<BehaviourEntry> Automaton::entries() const {
  std::vector<BehaviourEntry> out;
  out.reserve(count_);
  for (int z = 1; z <= kNumStates; ++z) {
    for (int v = 0; v < inputs_; ++v) {
      for (const auto& kv : rows_[row(z, v)]) {
        for (const auto& e : kv.second) out.push_back({z, v, e.first, kv.first, e.second});
      }
    }
  }
  return out;
}

const std::vector<std::pair<int, double>>* Automaton::find(int z, int v, int w) const {
  const auto& r = rows_.at(row(z, v));
  const auto it = r.find(w);
  return it == r.end() ? nullptr : &it->second;
}

double Automaton::L(int z_next, int w, int z, int v) const {
  const auto* e = find(z, v, w);
  if (!e) return 0.0;
  for (const auto& x : *e) {
    if (x.first == z_next) return x.second;
  }
  return 0.0;
}

const std::vector<double>& Automaton::transition(int z, int v) const {
  return transition_.at(row(z, v));
}

bool Automaton::produces(int v, int w) const {
  for (int z = 1; z <= kNumStates; ++z) {
    if (find(z, v, w)) return true;
  }
  return false;
}

const char* stepStatusName(StepStatus s) {
  switch (s) {
    case StepStatus::kOk:
      return "ok";
    case StepStatus::kUninformative:
      return "uninformative";
    case StepStatus::kInconsistent:
      return "inconsistent";
  }
  return "?";
}

Observer::Observer(const Automaton& automaton, ObserverOptions options)
    : a_(&automaton), o_(options) {
  if (!(o_.floor >= 0.0 && o_.floor < 1.0)) {
    throw std::invalid_argument("Observer: floor must be in [0, 1), got " +
                                std::to_string(o_.floor));
  }
  if (automaton.initial().size() != static_cast<std::size_t>(kNumStates)) {
    throw std::invalid_argument("Observer: the automaton is empty");
  }
  reset();
}

void Observer::reset() { reset(a_->initial()); }

void Observer::reset(const std::vector<double>& p) {
  if (p.size() != static_cast<std::size_t>(kNumStates)) {
    throw std::invalid_argument("Observer::reset: need 5 probabilities");
  }
  for (double x : p) {
    if (!(x >= 0.0) || !std::isfinite(x)) {
      throw std::invalid_argument("Observer::reset: negative or non-finite probability");
    }
  }
  p_ = p;
  if (!normalise(p_)) throw std::invalid_argument("Observer::reset: all probabilities are 0");
  filtered_ = p_;
  last_ = StepStatus::kOk;
}

StepStatus Observer::step(int v, int w) {
  if (v < 0 || v >= a_->inputs()) {
    throw std::invalid_argument("Observer::step: input v = " + std::to_string(v) + " out of range");
  }
  if (w < -1 || w >= a_->outputs()) {
    throw std::invalid_argument("Observer::step: output w = " + std::to_string(w) +
                                " out of range");
  }
  ++steps_;
  std::vector<double> next(kNumStates, 0.0), filt(kNumStates, 0.0);
  if (w < 0 || !a_->produces(v, w)) {
    // No information in the output: prediction with the marginal transition T(z' | z, v).
    for (int z = 1; z <= kNumStates; ++z) {
      const double pz = p_[static_cast<std::size_t>(z - 1)];
      if (pz == 0.0) continue;
      const auto& t = a_->transition(z, v);
      for (std::size_t j = 0; j < t.size(); ++j) next[j] += t[j] * pz;
    }
    filt = p_;
    last_ = StepStatus::kUninformative;
    ++uninformative_;
  } else {
    auto correct = [&](const std::vector<double>& prior) {
      std::fill(next.begin(), next.end(), 0.0);
      std::fill(filt.begin(), filt.end(), 0.0);
      for (int z = 1; z <= kNumStates; ++z) {
        const double pz = prior[static_cast<std::size_t>(z - 1)];
        if (pz == 0.0) continue;
        const auto* e = a_->find(z, v, w);
        if (!e) continue;
        for (const auto& x : *e) {
          next[static_cast<std::size_t>(x.first - 1)] += x.second * pz;
          filt[static_cast<std::size_t>(z - 1)] += x.second * pz;
        }
      }
      return normalise(next) && normalise(filt);
    };
    if (correct(p_)) {
      last_ = StepStatus::kOk;
    } else {
      // Inconsistent I/O: restart from a uniform belief on z_k (never all-zero, since some z
      // produces w for v).
      ++inconsistent_;
      last_ = StepStatus::kInconsistent;
      const std::vector<double> uniform(kNumStates, 1.0 / kNumStates);
      if (!correct(uniform)) {
        next = a_->initial();  // unreachable by construction; keep a valid belief anyway
        filt = next;
      }
    }
  }
  normalise(next);
  if (o_.floor > 0.0) {
    for (double& x : next) x = (1.0 - o_.floor) * x + o_.floor / kNumStates;
  }
  p_ = next;
  filtered_ = filt;
  return last_;
}

int Observer::mostProbable() const { return static_cast<int>(argmax(p_)) + 1; }
int Observer::mostProbableFiltered() const { return static_cast<int>(argmax(filtered_)) + 1; }

std::vector<int> Observer::possibleStates() const {
  std::vector<int> out;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (p_[i] > o_.possible_threshold) out.push_back(static_cast<int>(i) + 1);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Model file

SemanticModel::SemanticModel(std::vector<FeatureQuantiser> features, MotionQuantiser motion,
                             Automaton automaton, std::map<std::string, std::string> provenance)
    : features_(std::move(features)),
      motion_(std::move(motion)),
      automaton_(std::move(automaton)),
      provenance_(std::move(provenance)) {
  std::vector<int> radices;
  std::set<std::string> names;
  for (const auto& f : features_) {
    if (f.name.empty() || !names.insert(f.name).second) {
      throw std::invalid_argument("SemanticModel: empty or duplicate feature name '" + f.name +
                                  "'");
    }
    radices.push_back(f.quantiser.levels());
  }
  alphabet_ = OutputAlphabet(radices);
  if (alphabet_.size() != automaton_.outputs()) {
    throw std::invalid_argument(
        "SemanticModel: the automaton has " + std::to_string(automaton_.outputs()) +
        " outputs, the quantisers give " + std::to_string(alphabet_.size()));
  }
  if (motion_.inputs() != automaton_.inputs()) {
    throw std::invalid_argument(
        "SemanticModel: the automaton has " + std::to_string(automaton_.inputs()) +
        " inputs, the motion quantiser gives " + std::to_string(motion_.inputs()));
  }
}

std::vector<std::string> SemanticModel::featureNames() const {
  std::vector<std::string> out;
  for (const auto& f : features_) out.push_back(f.name);
  return out;
}

std::vector<int> SemanticModel::levels(const std::vector<double>& frame) const {
  if (frame.size() != features_.size()) {
    throw std::invalid_argument("SemanticModel: frame has " + std::to_string(frame.size()) +
                                " values, the model " + std::to_string(features_.size()) +
                                " features");
  }
  std::vector<int> l(frame.size());
  for (std::size_t i = 0; i < frame.size(); ++i) l[i] = features_[i].quantiser.quantise(frame[i]);
  return l;
}

int SemanticModel::outputSymbol(const std::vector<double>& frame) const {
  return alphabet_.combine(levels(frame));
}

std::vector<std::size_t> SemanticModel::featureIndices(
    const std::vector<std::string>& caller_names) const {
  std::vector<std::size_t> out;
  for (const auto& f : features_) {
    const auto it = std::find(caller_names.begin(), caller_names.end(), f.name);
    if (it == caller_names.end()) {
      throw std::invalid_argument("the model needs feature '" + f.name +
                                  "', which the frame does not provide");
    }
    out.push_back(static_cast<std::size_t>(it - caller_names.begin()));
  }
  return out;
}

namespace {
std::vector<double> increasing(const DataNode& n) {
  const std::vector<double> b = n.asDoubles(0, 1000);
  for (std::size_t i = 1; i < b.size(); ++i) {
    if (!(b[i] > b[i - 1])) n.at(i).fail("boundaries must be strictly increasing");
  }
  return b;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

// Shortest decimal text that reads back as exactly x (15 to 17 significant digits).
std::string exact(double x) {
  for (int digits = 15; digits < 17; ++digits) {
    std::ostringstream os;
    os << std::setprecision(digits) << x;
    if (std::stod(os.str()) == x) return os.str();
  }
  std::ostringstream os;
  os << std::setprecision(17) << x;
  return os.str();
}

void writeList(std::ostream& os, const std::vector<double>& v) {
  os << "[";
  for (std::size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << exact(v[i]);
  os << "]";
}
}  // namespace

namespace {
// Version 1: the entries of L as listed, each row (z, v) summing to 1.
std::vector<BehaviourEntry> behaviourEntries(const DataNode& beh, long nv, long nw) {
  const std::size_t ne = beh.size(1);
  std::vector<BehaviourEntry> entries;
  entries.reserve(ne);
  const std::size_t nrows = static_cast<std::size_t>(kNumStates * nv);
  std::vector<double> sums(nrows, 0.0);
  std::vector<long> first(nrows, -1);
  std::set<std::tuple<int, int, int, int>> seen;
  for (std::size_t i = 0; i < ne; ++i) {
    const DataNode e = beh.at(i);
    e.size(5, 5);
    BehaviourEntry b;
    b.z = static_cast<int>(e.at(0).asInt(1, kNumStates));
    b.v = static_cast<int>(e.at(1).asInt(0, nv - 1));
    b.z_next = static_cast<int>(e.at(2).asInt(1, kNumStates));
    b.w = static_cast<int>(e.at(3).asInt(0, nw - 1));
    b.p = e.at(4).asDouble(0.0, 1.0);
    if (!seen.insert({b.z, b.v, b.z_next, b.w}).second) {
      e.fail("duplicate entry for (z, v, z', w)");
    }
    const std::size_t r = static_cast<std::size_t>((b.z - 1) * nv + b.v);
    sums[r] += b.p;
    if (first[r] < 0) first[r] = static_cast<long>(i);
    entries.push_back(b);
  }
  for (int z = 1; z <= kNumStates; ++z) {
    for (long v = 0; v < nv; ++v) {
      const std::size_t r = static_cast<std::size_t>((z - 1) * nv + v);
      if (std::abs(sums[r] - 1.0) > kSumTolerance) {
        std::ostringstream os;
        os << std::setprecision(10) << "sum over (z', w) of L(. | z = " << stateText(z)
           << ", v = " << v << ") is " << sums[r] << ", must be 1 (within 1e-6)";
        if (first[r] < 0) beh.fail(os.str() + "; there is no entry for it");
        beh.at(static_cast<std::size_t>(first[r])).fail(os.str());
      }
    }
  }
  return entries;
}

// Version 2: L(z', w | z, v) = T(z' | z, v) O(w | z), T listed per (z, v) and O per output
// symbol (the symbols absent have O = 0); every T row and every O column sums to 1.
std::vector<BehaviourEntry> factorisedEntries(const DataNode& tn, const DataNode& on, long nv,
                                              long nw) {
  const std::size_t nrows = static_cast<std::size_t>(kNumStates * nv);
  std::vector<std::vector<double>> T(nrows);
  const std::size_t nt = tn.size(nrows, nrows);
  for (std::size_t i = 0; i < nt; ++i) {
    const DataNode e = tn.at(i);
    e.size(3, 3);
    const int z = static_cast<int>(e.at(0).asInt(1, kNumStates));
    const long v = e.at(1).asInt(0, nv - 1);
    const std::size_t r = static_cast<std::size_t>((z - 1) * nv + v);
    if (!T[r].empty()) e.fail("duplicate transition row for (z, v)");
    const DataNode pn = e.at(2);
    T[r] = pn.asDoubles(kNumStates, kNumStates);
    double sum = 0.0;
    for (std::size_t k = 0; k < T[r].size(); ++k) {
      if (!(T[r][k] >= 0.0 && T[r][k] <= 1.0)) pn.at(k).fail("must be in [0, 1]");
      sum += T[r][k];
    }
    if (std::abs(sum - 1.0) > kSumTolerance) {
      std::ostringstream os;
      os << std::setprecision(10) << "T(. | z = " << stateText(z) << ", v = " << v << ") sums to "
         << sum << ", must be 1 (within 1e-6)";
      e.fail(os.str());
    }
  }
  const std::size_t no = on.size(1, static_cast<std::size_t>(nw));
  std::vector<std::pair<int, std::vector<double>>> O;
  O.reserve(no);
  std::vector<double> osum(kNumStates, 0.0);
  std::set<long> ws;
  for (std::size_t i = 0; i < no; ++i) {
    const DataNode e = on.at(i);
    e.size(2, 2);
    const long w = e.at(0).asInt(0, nw - 1);
    if (!ws.insert(w).second) e.at(0).fail("duplicate output symbol");
    const DataNode pn = e.at(1);
    std::vector<double> p = pn.asDoubles(kNumStates, kNumStates);
    for (std::size_t k = 0; k < p.size(); ++k) {
      if (!(p[k] >= 0.0 && p[k] <= 1.0)) pn.at(k).fail("must be in [0, 1]");
      osum[k] += p[k];
    }
    O.emplace_back(static_cast<int>(w), std::move(p));
  }
  for (int z = 1; z <= kNumStates; ++z) {
    if (std::abs(osum[static_cast<std::size_t>(z - 1)] - 1.0) > kSumTolerance) {
      std::ostringstream os;
      os << std::setprecision(10) << "O(. | z = " << stateText(z) << ") sums to "
         << osum[static_cast<std::size_t>(z - 1)] << " over the symbols, must be 1 (within 1e-6)";
      on.fail(os.str());
    }
  }
  std::vector<BehaviourEntry> entries;
  entries.reserve(O.size() * nrows * kNumStates);
  for (int z = 1; z <= kNumStates; ++z) {
    for (long v = 0; v < nv; ++v) {
      const auto& t = T[static_cast<std::size_t>((z - 1) * nv + v)];
      for (const auto& [w, p] : O) {
        const double o = p[static_cast<std::size_t>(z - 1)];
        if (o == 0.0) continue;
        for (int zn = 1; zn <= kNumStates; ++zn) {
          const double l = t[static_cast<std::size_t>(zn - 1)] * o;
          if (l > 0.0) entries.push_back({z, static_cast<int>(v), zn, w, l});
        }
      }
    }
  }
  return entries;
}

SemanticModel modelFromNode(const DataNode& root) {
  const DataNode format = root["format"];
  if (format.asString() != "orchard_semantic_model") {
    format.fail("must be orchard_semantic_model");
  }
  const long version = root["version"].asInt(1, 2);
  if (version == 1) {
    root.allowOnly({"format", "version", "states", "provenance", "features", "motion", "inputs",
                    "outputs", "initial", "behaviour"});
  } else {
    root.allowOnly({"format", "version", "states", "provenance", "features", "motion", "inputs",
                    "outputs", "initial", "transition", "output"});
  }
  const DataNode states = root["states"];
  const std::size_t ns = states.size(kNumStates, kNumStates);
  for (std::size_t i = 0; i < ns; ++i) {
    const std::string name = states.at(i).asString();
    if (stateFromName(name) == 0) {
      states.at(i).fail(
          "unknown semantic state (known: open_field, headland, dense_trees, "
          "sparse_trees, end_of_row)");
    }
    if (stateFromName(name) != static_cast<int>(i) + 1) {
      states.at(i).fail("states must be listed in the order of their ids, expected '" +
                        stateNames()[i] + "'");
    }
  }
  std::map<std::string, std::string> provenance;
  if (auto p = root.optional("provenance")) {
    for (const std::string& k : p->keys()) {
      const DataNode v = (*p)[k];
      if (!v.isScalar()) v.fail("provenance values must be text or numbers");
      provenance[k] = v.asString();
    }
  }
  const DataNode fl = root["features"];
  std::vector<FeatureQuantiser> features;
  std::set<std::string> names;
  for (std::size_t i = 0; i < fl.size(1, 64); ++i) {
    const DataNode f = fl.at(i);
    f.allowOnly({"name", "boundaries"});
    const DataNode name = f["name"];
    FeatureQuantiser fq;
    fq.name = name.asString();
    if (!names.insert(fq.name).second) name.fail("duplicate feature name");
    fq.quantiser = Quantiser(increasing(f["boundaries"]));
    features.push_back(fq);
  }
  const DataNode m = root["motion"];
  m.allowOnly({"speed_boundaries", "yaw_rate_boundaries"});
  MotionQuantiser motion;
  motion.speed_boundaries = increasing(m["speed_boundaries"]);
  motion.yaw_rate_boundaries = increasing(m["yaw_rate_boundaries"]);
  for (const char* key : {"speed_boundaries", "yaw_rate_boundaries"}) {
    const DataNode b = m[key];
    for (std::size_t i = 0; i < b.size(); ++i) {
      if (!(b.at(i).asDouble() > 0.0))
        b.at(i).fail("must be > 0 (it bounds |speed| or |yaw rate|)");
    }
  }
  std::vector<int> radices;
  for (const auto& f : features) radices.push_back(f.quantiser.levels());
  long nw = 1;
  for (int r : radices) nw *= r;
  const DataNode inputs = root["inputs"];
  const long nv = inputs.asInt(1, 1 << 20);
  if (nv != motion.inputs()) {
    inputs.fail("must equal the number of motion levels (" + std::to_string(motion.inputs()) + ")");
  }
  const DataNode outputs = root["outputs"];
  const long nw_file = outputs.asInt(1, OutputAlphabet::kMaxSize);
  if (nw_file != nw) {
    outputs.fail("must equal the product of the feature levels (" + std::to_string(nw) + ")");
  }
  const DataNode init = root["initial"];
  const std::vector<double> initial = init.asDoubles(kNumStates, kNumStates);
  double s0 = 0.0;
  for (std::size_t i = 0; i < initial.size(); ++i) {
    if (!(initial[i] >= 0.0 && initial[i] <= 1.0)) init.at(i).fail("must be in [0, 1]");
    s0 += initial[i];
  }
  if (std::abs(s0 - 1.0) > kSumTolerance) {
    std::ostringstream os;
    os << std::setprecision(10) << "P(z0) must sum to 1 (within 1e-6), sums to " << s0;
    init.fail(os.str());
  }
  std::vector<BehaviourEntry> entries =
      version == 1 ? behaviourEntries(root["behaviour"], nv, nw)
                   : factorisedEntries(root["transition"], root["output"], nv, nw);
  Automaton a(static_cast<int>(nv), static_cast<int>(nw), entries, initial);
  return SemanticModel(features, motion, a, provenance);
}
}  // namespace

SemanticModel SemanticModel::loadFile(const std::string& path) {
  return modelFromNode(DataNode::loadFile(path));
}

SemanticModel SemanticModel::loadString(const std::string& text, const std::string& source) {
  return modelFromNode(DataNode::loadString(text, source));
}

namespace {
// T(z' | z, v) and O(w | z) of an automaton whose L factorises as T O (the trainer's
// factorised estimator), within a relative 1e-9; false if it does not.
bool factorise(const Automaton& a, std::vector<std::vector<double>>& T,
               std::map<int, std::vector<double>>& O) {
  const int nv = a.inputs();
  T.assign(static_cast<std::size_t>(kNumStates * nv), {});
  O.clear();
  for (int z = 1; z <= kNumStates; ++z)
    for (int v = 0; v < nv; ++v) T[static_cast<std::size_t>((z - 1) * nv + v)] = a.transition(z, v);
  // O(w | z, v) = sum_z' L(z', w | z, v); it must not depend on v
  std::map<std::tuple<int, int, int>, double> ow;  // (z, v, w) -> O
  const auto entries = a.entries();
  for (const auto& e : entries) ow[{e.z, e.v, e.w}] += e.p;
  auto close = [](double x, double y) {
    return std::abs(x - y) <= 1e-9 * std::max(std::abs(x), std::abs(y)) + 1e-300;
  };
  for (const auto& [k, o] : ow) {
    const auto [z, v, w] = k;
    auto& col = O[w];
    if (col.empty()) col.assign(kNumStates, -1.0);
    double& slot = col[static_cast<std::size_t>(z - 1)];
    if (slot < 0.0) {
      if (v != 0) return false;  // absent for v = 0 but present for another v
      slot = o;
    } else if (!close(slot, o)) {
      return false;
    }
  }
  for (auto& [w, col] : O) {
    for (double& c : col) c = std::max(c, 0.0);
  }
  // every (z, v) has the same symbols, and L = T O entry by entry
  std::size_t expected = 0;
  for (int z = 1; z <= kNumStates; ++z) {
    for (int v = 0; v < nv; ++v) {
      const auto& t = T[static_cast<std::size_t>((z - 1) * nv + v)];
      for (const auto& [w, col] : O) {
        const double o = col[static_cast<std::size_t>(z - 1)];
        for (int zn = 1; zn <= kNumStates; ++zn) {
          const double l = t[static_cast<std::size_t>(zn - 1)] * o;
          if (l > 0.0) ++expected;
          if (!close(a.L(zn, w, z, v), l)) return false;
        }
      }
    }
  }
  return expected == entries.size();
}
}  // namespace

std::string SemanticModel::toYaml(const std::vector<std::string>& header) const {
  std::vector<std::vector<double>> T;
  std::map<int, std::vector<double>> O;
  const bool factorised = factorise(automaton_, T, O);
  std::ostringstream os;
  for (const auto& h : header) os << "# " << h << "\n";
  os << "# Semantic model (orchard_semantic, README \"Semantic model file\"): quantisers of the\n"
     << "# indicators and of the motion, and the stochastic automaton\n"
     << "# L(z', w | z, v) = P(z_{k+1} = z', w_k = w | z_k = z, v_k = v).\n";
  os << "format: orchard_semantic_model\nversion: " << (factorised ? 2 : 1) << "\n";
  os << "states: [open_field, headland, dense_trees, sparse_trees, end_of_row]  # ids 1..5\n";
  os << "provenance:\n";
  for (const auto& kv : provenance_) {
    std::string key;
    for (char c : kv.first) key += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    if (!kv.second.empty()) os << "  " << key << ": " << quoted(kv.second) << "\n";
  }
  if (provenance_.empty()) os << "  {}\n";
  os << "# w = l_0 + r_0 (l_1 + r_1 (l_2 + ...)), l_i = level of feature i (mixed radix in this\n"
     << "# order); level = number of boundaries <= value\n";
  os << "features:\n";
  for (const auto& f : features_) {
    os << "  - {name: " << quoted(f.name) << ", boundaries: ";
    writeList(os, f.quantiser.boundaries());
    os << "}  # " << f.quantiser.levels() << " levels\n";
  }
  os << "# v = s + n_s r, s = level of |speed|, r = level of |yaw rate|\n";
  os << "motion: {speed_boundaries: ";
  writeList(os, motion_.speed_boundaries);
  os << ", yaw_rate_boundaries: ";
  writeList(os, motion_.yaw_rate_boundaries);
  os << "}\n";
  os << "inputs: " << automaton_.inputs() << "\n";
  os << "outputs: " << automaton_.outputs() << "\n";
  os << "initial: ";
  writeList(os, automaton_.initial());
  os << "  # P(z0), index = state id - 1\n";
  if (factorised) {
    os << "# L(z', w | z, v) = T(z' | z, v) O(w | z)\n"
       << "# [z, v, [T(z' | z, v) for z' = 1..5]]\n";
    os << "transition:\n";
    for (int z = 1; z <= kNumStates; ++z) {
      for (int v = 0; v < automaton_.inputs(); ++v) {
        os << "  - [" << z << ", " << v << ", ";
        writeList(os, T[static_cast<std::size_t>((z - 1) * automaton_.inputs() + v)]);
        os << "]\n";
      }
    }
    os << "# [w, [O(w | z) for z = 1..5]]; symbols absent here have O = 0\n";
    os << "output:\n";
    for (const auto& [w, col] : O) {
      os << "  - [" << w << ", ";
      writeList(os, col);
      os << "]\n";
    }
    return os.str();
  }
  os << "# [z, v, z_next, w, L(z_next, w | z, v)]; absent entries are 0\n";
  os << "behaviour:\n";
  for (const auto& e : automaton_.entries()) {
    os << "  - [" << e.z << ", " << e.v << ", " << e.z_next << ", " << e.w << ", " << exact(e.p)
       << "]\n";
  }
  return os.str();
}

void SemanticModel::saveFile(const std::string& path,
                             const std::vector<std::string>& header) const {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open the file for writing");
  out << toYaml(header);
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace orchard_semantic
