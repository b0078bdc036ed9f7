// Supervisor of the localisation (SPEC.md section 3): a discrete-event automaton whose state
// is the vector of sensor validities kappa_l in {0,1}. Events are the hypothesis decisions
// (H1 faulty / H0 normal) of the residual tests after isolation; actions are the residual set
// (the sensors the structural analysis is run for) and the sensors fused by the filter.
// Layered with the semantic state: s_{k+1} = A(e_k, s_k, s_sem), u_k = U(s_k).
//
// The automaton is DATA (config/localisation_supervisor.yaml), validated at load:
//  - sensors, each with a re-inclusion hold time (s, >= 0);
//  - semantic states, each with the sensors it makes unavailable (e.g. no rows in headland);
//  - modes in priority order (the FIRST mode whose condition holds is the mode). A condition
//    is on the usable vector (valid AND available in the semantic state): `all` sensors usable,
//    `none` of some usable, `any` of a list of groups (each group all usable). Every mode has
//    an action (`fuse`: sensors fused; the residuals in use follow from the sensors and the
//    semantic state, config/residuals.yaml) and `gives` (pose | position | none).
//  - every one of the 2^n usable vectors must match a mode; a mode giving `none` must be
//    matched exactly when no position source (also data: `position_sources`, groups) is usable.
//
// Semantics of the events:
//  - H1 with isolated = true excludes the sensor (kappa = 0) and restarts its H0 clock;
//  - H1 with isolated = false (a group of candidates) excludes nothing: the mode keeps and the
//    state is flagged `ambiguous` (reported); for an already excluded sensor it restarts its H0
//    clock (the fault may still be there);
//  - an excluded sensor is re-included when H0 has held for its hold time: the first H0 after
//    the last H1 starts the clock, an H0 event at time >= start + hold re-includes it.
// Fused sensors are always the mode's `fuse` list restricted to the usable sensors, so an
// excluded or semantically unavailable sensor is never fused. Time comes from the caller.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "orchard_localisation/hypothesis_tests.hpp"

namespace orchard_common {
class DataNode;
}

namespace orchard_localisation {

struct SensorDecision {
  std::string sensor;
  Hypothesis decision = Hypothesis::kH0;
  bool isolated = true;  // false: the sensor is one of several candidates of a group alarm
};

struct SupervisorTransition {
  double time = 0.0;
  std::string from;    // mode before
  std::string to;      // mode after
  std::string reason;  // e.g. "exclude gps (isolated H1)", "reinclude gps (H0 held 5 s)"
};

struct ModeCondition {
  std::vector<std::size_t> all;               // all usable
  std::vector<std::size_t> none;              // none usable
  std::vector<std::vector<std::size_t>> any;  // at least one group all usable (if non-empty)
  bool matches(const std::vector<bool>& usable) const;
};

enum class ModeGives { kPose, kPosition, kNone };

struct SupervisorMode {
  std::string name;
  ModeCondition condition;
  std::vector<std::size_t> fuse;  // sensor indices fused by the filter (restricted to usable)
  ModeGives gives = ModeGives::kPose;
};

/// A motion model of the prediction: where its speed and its turn rate come from. Sources
/// (the localiser implements them): speed encoder | gps (GNSS velocity) | none; turn gyro |
/// steering | encoder (wheel difference) | none. `none` is no source: the value is taken as 0
/// and the covariance grows by the process noise of what it could be.
struct MotionModel {
  std::string name;
  std::string speed, turn;
  std::vector<std::size_t> sensors;  ///< the sensors its sources read
};

struct SemanticAvailability {
  std::string name;
  std::vector<bool> unavailable;  // per sensor
};

class SupervisorModel {
 public:
  /// Loads and validates the automaton; errors are orchard_common::DataFileError.
  static SupervisorModel loadFile(const std::string& path);
  static SupervisorModel loadString(const std::string& text, const std::string& source);

  const std::vector<std::string>& sensors() const { return sensors_; }
  const std::vector<double>& holdTimes() const { return hold_; }
  const std::vector<SemanticAvailability>& semanticStates() const { return semantic_; }
  const std::vector<SupervisorMode>& modes() const { return modes_; }
  const std::vector<std::vector<std::size_t>>& positionSources() const { return position_; }
  std::optional<std::size_t> sensorIndex(const std::string& name) const;
  std::optional<std::size_t> semanticIndex(const std::string& name) const;
  /// Index of the first mode matching `usable` (validated to exist for every vector).
  std::size_t modeFor(const std::vector<bool>& usable) const;
  /// True if some position source group is all usable.
  bool positionAvailable(const std::vector<bool>& usable) const;
  /// Motion models in priority order (the last needs no sensor).
  const std::vector<MotionModel>& motionModels() const { return motion_; }
  /// Index of the first motion model whose sensors are all in `fused` (per sensor).
  std::size_t motionModelFor(const std::vector<bool>& fused) const;
  /// Per sensor: fused in `mode` with these usable sensors (the mode's `fuse` among them).
  std::vector<bool> fusedMask(const SupervisorMode& mode, const std::vector<bool>& usable) const;

 private:
  static SupervisorModel fromNode(const orchard_common::DataNode& root);
  std::vector<std::string> sensors_;
  std::vector<double> hold_;
  std::vector<SemanticAvailability> semantic_;
  std::vector<SupervisorMode> modes_;
  std::vector<MotionModel> motion_;
  std::vector<std::vector<std::size_t>> position_;
};

class Supervisor {
 public:
  /// Starts with every sensor valid, in `initial_semantic` (a declared semantic state).
  Supervisor(SupervisorModel model, const std::string& initial_semantic, double time = 0.0);

  /// One step: applies the events at `time` in semantic state `semantic` and returns the mode.
  /// Unknown sensor or semantic names, or time going backwards, throw std::invalid_argument.
  const std::string& update(double time, const std::string& semantic,
                            const std::vector<SensorDecision>& events);

  const SupervisorModel& model() const { return *model_; }
  const std::vector<bool>& validity() const { return valid_; }  ///< kappa_l
  std::vector<bool> usable() const;  ///< valid and available in the semantic state
  const std::string& mode() const { return model_->modes()[mode_].name; }
  const SupervisorMode& modeData() const { return model_->modes()[mode_]; }
  std::vector<std::string> fusedSensors() const;
  std::vector<bool> fusedMask() const;  ///< per sensor: fused in this mode
  /// The motion model of the prediction in this mode: the first whose sensors are all fused.
  const MotionModel& motionModel() const;
  /// Sensors the residuals (structural analysis) are to be computed for: the usable ones.
  std::vector<std::string> residualSensors() const;
  bool ambiguous() const { return ambiguous_; }  ///< last update had a non-isolated H1
  bool lost() const { return modeData().gives == ModeGives::kNone; }
  const std::vector<SupervisorTransition>& history() const { return history_; }
  /// Time of the last exclusion of a sensor (nullopt if never excluded).
  std::optional<double> excludedAt(std::size_t sensor) const { return excluded_at_[sensor]; }

 private:
  std::shared_ptr<const SupervisorModel> model_;  ///< shared by copies (filter history)
  std::size_t semantic_;
  std::size_t mode_;
  double time_;
  bool ambiguous_ = false;
  std::vector<bool> valid_;
  std::vector<std::optional<double>> h0_since_;
  std::vector<std::optional<double>> excluded_at_;
  std::vector<SupervisorTransition> history_;
};

}  // namespace orchard_localisation
