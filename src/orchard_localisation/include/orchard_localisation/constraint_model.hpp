// The localisation's constraint model as data (SPEC.md section 3, Table 1 of the chapter):
// unknown and known variables, and constraints that each name the variables they involve,
// the sensor they belong to (measurement constraints) and the semantic states that drop
// them (e.g. the laser's row constraints in the headland). ROS-free.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace orchard_common {
class DataNode;
}

namespace orchard_localisation {

struct Constraint {
  std::string name;                     ///< e.g. "c1", "m5"; unique in the model
  std::vector<std::string> variables;   ///< unknown and known variables it involves
  std::string sensor;                   ///< sensor of a measurement constraint, "" otherwise
  std::vector<std::string> dropped_in;  ///< semantic states in which it is unavailable
  bool differential = false;  ///< involves a time integral/derivative (c4, c5): causality note
  /// Unknowns the constraint can be solved for (non-invertible constraints; for a
  /// differential one, integral causality). Empty = any unknown it involves, except that a
  /// differential constraint defaults to its first unknown (the integrated state).
  std::vector<std::string> solvable_for;
  /// Name of the equation's functions (residual_generator.hpp, tractorEquations()); "" =
  /// none (the constraint is used by the structural analysis and the observer only).
  std::string equation;
  /// Not in Table 1 of the chapter (`extension: true`): left out by withoutExtensions().
  bool extension = false;
  std::string description;
};

/// Sensor and semantic-state names a variant is asked for that the model does not declare.
class ModelVariantError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class ConstraintModel {
 public:
  /// Loads a model file; every error is an orchard_common::DataFileError naming the file,
  /// the field and the value (undeclared variable, duplicate name, undeclared sensor ...).
  static ConstraintModel loadFile(const std::string& path);
  static ConstraintModel fromNode(const orchard_common::DataNode& root);

  const std::string& source() const { return source_; }
  const std::vector<std::string>& unknowns() const { return unknowns_; }
  const std::vector<std::string>& known() const { return known_; }
  const std::vector<std::string>& sensors() const { return sensors_; }
  const std::vector<std::string>& semanticStates() const { return semantic_states_; }
  const std::vector<Constraint>& constraints() const { return constraints_; }
  bool isUnknown(const std::string& variable) const;

  /// The model with the measurement constraints of sensors not in `available_sensors`
  /// removed, and the constraints `semantic_state` drops removed ("" = no state).
  /// Undeclared sensor or state names throw ModelVariantError naming the value.
  ConstraintModel variant(const std::vector<std::string>& available_sensors,
                          const std::string& semantic_state = "") const;
  /// The model without the named constraints (e.g. {"c7"}: Table 1 of the chapter).
  /// Unknown names throw ModelVariantError.
  ConstraintModel without(const std::vector<std::string>& constraint_names) const;
  /// The model without its `extension: true` constraints (the chapter's Table 1).
  ConstraintModel withoutExtensions() const;

 private:
  std::string source_;
  std::vector<std::string> unknowns_, known_, sensors_, semantic_states_;
  std::vector<Constraint> constraints_;
};

}  // namespace orchard_localisation
