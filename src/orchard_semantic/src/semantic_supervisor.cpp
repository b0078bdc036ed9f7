#include "orchard_semantic/semantic_supervisor.hpp"

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "orchard_common/data_file.hpp"

namespace orchard_semantic {

using orchard_common::DataNode;
using orchard_map::Label;

namespace {
std::size_t idx(Label l) { return static_cast<std::size_t>(l) - 1; }

Label labelOf(const DataNode& n) {
  const auto l = orchard_map::labelFromName(n.asString());
  if (!l) {
    n.fail(
        "unknown semantic state (open_field, headland, dense_trees, sparse_trees, "
        "end_of_row)");
  }
  return *l;
}

SemanticSupervisorConfig fromNode(const DataNode& root) {
  root.allowOnly({"inconsistency_hold", "recovery_hold", "compatible", "row_localiser_states"});
  SemanticSupervisorConfig c;
  constexpr double kMaxHold = 3600.0;  // s; longer holds would disable the supervision
  c.inconsistency_hold = root["inconsistency_hold"].asDouble(0.0, kMaxHold);
  c.recovery_hold = root["recovery_hold"].asDouble(0.0, kMaxHold);
  const DataNode comp = root["compatible"];
  std::set<std::pair<std::size_t, std::size_t>> seen;
  for (std::size_t i = 0; i < comp.size(); ++i) {
    const DataNode e = comp.at(i);
    e.allowOnly({"detected", "map"});
    const Label d = labelOf(e["detected"]);
    const Label m = labelOf(e["map"]);
    if (d == m) e.fail("a state is always compatible with itself; list only different states");
    if (!seen.insert({idx(d), idx(m)}).second) e.fail("duplicate pair");
    c.compatible[idx(d)][idx(m)] = true;
  }
  const DataNode rows = root["row_localiser_states"];
  c.row_localiser_states.fill(false);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Label l = labelOf(rows.at(i));
    if (c.row_localiser_states[idx(l)]) rows.at(i).fail("listed twice");
    c.row_localiser_states[idx(l)] = true;
  }
  return c;
}
}  // namespace

SemanticSupervisorConfig::SemanticSupervisorConfig() {
  for (auto& r : compatible) r.fill(false);
  for (std::size_t i = 0; i < compatible.size(); ++i) compatible[i][i] = true;
  row_localiser_states.fill(false);
  row_localiser_states[idx(Label::kDenseTrees)] = true;
  row_localiser_states[idx(Label::kSparseTrees)] = true;
  row_localiser_states[idx(Label::kEndOfRow)] = true;
}

SemanticSupervisorConfig SemanticSupervisorConfig::loadFile(const std::string& path) {
  return fromNode(DataNode::loadFile(path));
}

SemanticSupervisorConfig SemanticSupervisorConfig::loadString(const std::string& text,
                                                              const std::string& source) {
  return fromNode(DataNode::loadString(text, source));
}

bool SemanticSupervisorConfig::isCompatible(Label detected, Label map) const {
  return compatible.at(idx(detected)).at(idx(map));
}

SemanticSupervisor::SemanticSupervisor(SemanticSupervisorConfig config,
                                       const orchard_map::OrchardMap* map)
    : config_(std::move(config)), map_(map) {
  if (!(config_.inconsistency_hold >= 0.0) || !(config_.recovery_hold >= 0.0)) {
    throw std::invalid_argument("SemanticSupervisor: holds must be >= 0");
  }
  reset();
}

void SemanticSupervisor::reset() {
  out_ = SemanticSupervisorOutput{};
  started_ = false;
  run_start_ = -1.0;
}

const SemanticSupervisorOutput& SemanticSupervisor::update(double time, Label detected,
                                                           const orchard_map::Point2& position) {
  if (!map_) throw std::invalid_argument("SemanticSupervisor: no map given");
  return update(time, detected, map_->labelAt(position));
}

const SemanticSupervisorOutput& SemanticSupervisor::update(double time, Label detected,
                                                           Label map_state) {
  if (!std::isfinite(time)) throw std::invalid_argument("SemanticSupervisor: time not finite");
  if (started_ && time < last_time_) {
    throw std::invalid_argument("SemanticSupervisor: time went backwards (" + std::to_string(time) +
                                " < " + std::to_string(last_time_) + ")");
  }
  if (static_cast<int>(detected) < 1 || static_cast<int>(detected) > orchard_map::kNumLabels ||
      static_cast<int>(map_state) < 1 || static_cast<int>(map_state) > orchard_map::kNumLabels) {
    throw std::invalid_argument("SemanticSupervisor: state id out of 1..5");
  }
  started_ = true;
  last_time_ = time;
  out_.state = detected;
  out_.map_state = map_state;
  out_.compatible = config_.isCompatible(detected, map_state);
  if (out_.compatible == out_.consistent) {
    run_start_ = -1.0;  // the frame agrees with the verdict
  } else {
    if (run_start_ < 0.0) run_start_ = time;
    const double hold = out_.consistent ? config_.inconsistency_hold : config_.recovery_hold;
    if (time - run_start_ >= hold) {
      out_.consistent = !out_.consistent;
      run_start_ = -1.0;
    }
  }
  out_.pending_since = run_start_;
  out_.row_localiser_allowed = out_.consistent && config_.row_localiser_states[idx(map_state)] &&
                               config_.row_localiser_states[idx(detected)];
  return out_;
}

}  // namespace orchard_semantic
