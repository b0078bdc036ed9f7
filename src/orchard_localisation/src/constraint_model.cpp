#include "orchard_localisation/constraint_model.hpp"

#include <algorithm>
#include <set>

#include "names.hpp"
#include "orchard_common/data_file.hpp"

namespace orchard_localisation {
namespace {

using orchard_common::DataNode;

using names::contains;
// A list of unique, non-empty names; a repeated name is an error at its element.
std::vector<std::string> uniqueNames(const DataNode& list, const char* what) {
  std::vector<std::string> out;
  const std::size_t n = list.size();
  for (std::size_t i = 0; i < n; ++i) {
    const DataNode item = list.at(i);
    const std::string name = item.asString();
    if (contains(out, name)) item.fail(std::string("duplicate ") + what + " name");
    out.push_back(name);
  }
  return out;
}

using names::joined;

}  // namespace

ConstraintModel ConstraintModel::loadFile(const std::string& path) {
  return fromNode(DataNode::loadFile(path));
}

ConstraintModel ConstraintModel::fromNode(const DataNode& root) {
  if (!root.isMap()) root.fail("the model must be a map of fields");
  root.allowOnly({"unknowns", "known", "sensors", "semantic_states", "constraints"});
  ConstraintModel m;
  m.source_ = root.file();
  m.unknowns_ = uniqueNames(root["unknowns"], "unknown variable");
  if (m.unknowns_.empty()) root["unknowns"].fail("at least one unknown variable is needed");
  if (auto known = root.optional("known")) {
    m.known_ = uniqueNames(*known, "known variable");
    for (std::size_t i = 0; i < m.known_.size(); ++i)
      if (contains(m.unknowns_, m.known_[i]))
        known->at(i).fail("declared both as unknown and as known variable");
  }
  if (auto sensors = root.optional("sensors")) m.sensors_ = uniqueNames(*sensors, "sensor");
  if (auto states = root.optional("semantic_states"))
    m.semantic_states_ = uniqueNames(*states, "semantic state");

  const DataNode list = root["constraints"];
  const std::size_t n = list.size(1);
  std::set<std::string> names;
  for (std::size_t i = 0; i < n; ++i) {
    const DataNode item = list.at(i);
    if (!item.isMap()) item.fail("a constraint must be a map with name and variables");
    item.allowOnly({"name", "variables", "sensor", "dropped_in", "differential", "solvable_for",
                    "equation", "extension", "description"});
    Constraint c;
    c.name = item["name"].asString();
    if (!names.insert(c.name).second) item["name"].fail("duplicate constraint name");
    const DataNode vars = item["variables"];
    const std::size_t nv = vars.size(1);
    for (std::size_t j = 0; j < nv; ++j) {
      const DataNode v = vars.at(j);
      const std::string name = v.asString();
      if (!contains(m.unknowns_, name) && !contains(m.known_, name))
        v.fail("not a declared variable (unknowns: " + joined(m.unknowns_) +
               "; known: " + joined(m.known_) + ")");
      if (contains(c.variables, name)) v.fail("variable listed twice in the constraint");
      c.variables.push_back(name);
    }
    if (auto sensor = item.optional("sensor")) {
      c.sensor = sensor->asString();
      if (!contains(m.sensors_, c.sensor))
        sensor->fail("not a declared sensor (sensors: " + joined(m.sensors_) + ")");
    }
    if (auto dropped = item.optional("dropped_in")) {
      c.dropped_in = uniqueNames(*dropped, "semantic state");
      for (std::size_t j = 0; j < c.dropped_in.size(); ++j)
        if (!contains(m.semantic_states_, c.dropped_in[j]))
          dropped->at(j).fail("not a declared semantic state (semantic_states: " +
                              joined(m.semantic_states_) + ")");
    }
    if (auto solvable = item.optional("solvable_for")) {
      c.solvable_for = uniqueNames(*solvable, "variable");
      for (std::size_t j = 0; j < c.solvable_for.size(); ++j)
        if (!contains(c.variables, c.solvable_for[j]) || !contains(m.unknowns_, c.solvable_for[j]))
          solvable->at(j).fail("not an unknown variable of this constraint");
    }
    c.differential = item.get("differential", false);
    c.equation = item.get("equation", "");
    c.extension = item.get("extension", false);
    c.description = item.get("description", "");
    m.constraints_.push_back(std::move(c));
  }
  return m;
}

bool ConstraintModel::isUnknown(const std::string& variable) const {
  return contains(unknowns_, variable);
}

ConstraintModel ConstraintModel::variant(const std::vector<std::string>& available_sensors,
                                         const std::string& semantic_state) const {
  for (const auto& s : available_sensors)
    if (!contains(sensors_, s))
      throw ModelVariantError("unknown sensor '" + s + "' (the model " + source_ +
                              " declares: " + joined(sensors_) + ")");
  if (!semantic_state.empty() && !contains(semantic_states_, semantic_state))
    throw ModelVariantError("unknown semantic state '" + semantic_state + "' (the model " +
                            source_ + " declares: " + joined(semantic_states_) + ")");
  ConstraintModel out = *this;
  out.constraints_.clear();
  for (const auto& c : constraints_) {
    if (!c.sensor.empty() && !contains(available_sensors, c.sensor)) continue;
    if (!semantic_state.empty() && contains(c.dropped_in, semantic_state)) continue;
    out.constraints_.push_back(c);
  }
  return out;
}

ConstraintModel ConstraintModel::without(const std::vector<std::string>& constraint_names) const {
  ConstraintModel out = *this;
  out.constraints_.clear();
  for (const auto& name : constraint_names)
    if (std::none_of(constraints_.begin(), constraints_.end(),
                     [&name](const Constraint& c) { return c.name == name; }))
      throw ModelVariantError("unknown constraint '" + name + "' (not in the model " + source_ +
                              ")");
  for (const auto& c : constraints_)
    if (!contains(constraint_names, c.name)) out.constraints_.push_back(c);
  return out;
}

ConstraintModel ConstraintModel::withoutExtensions() const {
  std::vector<std::string> names;
  for (const auto& c : constraints_)
    if (c.extension) names.push_back(c.name);
  return without(names);
}

}  // namespace orchard_localisation
