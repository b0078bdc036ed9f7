// Stochastic automaton S = <N_z, N_v, N_w, L, P(z0)> of the semantic states and its observer
// (SPEC.md section 4, eqs. 29-30), plus the model file that carries the automaton together
// with the quantisers that turn indicator frames and motion into its symbols.
//
// States z are the orchard_msgs/SemanticState ids 1..5 (open_field, headland, dense_trees,
// sparse_trees, end_of_row); arrays indexed by state use index z - 1. Inputs v (quantised
// motion) are 0 .. N_v - 1, outputs w (quantised indicators, mixed radix) 0 .. N_w - 1.
// L(z', w | z, v) = P(z_{k+1} = z', w_k = w | z_k = z, v_k = v) is stored sparsely: only
// non-zero entries exist.
//
// Observer: after step(v_k, w_k) the distribution is the prediction
//   P(z_{k+1} | k) = sum_z L(z', w_k | z, v_k) P(z_k | k-1) / normaliser
// and filtered() is the corrected distribution of the current state
//   P(z_k | k) ∝ P(z_k | k-1) sum_{z'} L(z', w_k | z_k, v_k).
// Special cases (never a division by zero):
//  - w_k missing (-1, an indicator was NaN) or a symbol that no entry of L produces for v_k:
//    the output carries no information; the step is a pure prediction with the marginal
//    T(z' | z, v) = sum_w L(z', w | z, v) (status kUninformative);
//  - the normaliser is 0 although w_k is known (I/O inconsistent with the model and the current
//    belief, e.g. after a kidnapping): status kInconsistent, the observer RESTARTS from a
//    uniform belief over z_k, i.e. P(z_{k+1}) ∝ sum_z L(z', w_k | z, v_k) / N_z; this is never 0
//    because w_k is produced for v_k by some z (else the step would be uninformative).
// Optional smoothing floor eps: after each step P <- (1 - eps) P + eps / N_z, which keeps every
// state reachable when L has zeros (eps = 0: off).
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "orchard_semantic/quantiser.hpp"

namespace orchard_semantic {

constexpr int kNumStates = 5;
/// Names of states 1..5 as in the map file ("open_field", ...); index z - 1.
const std::vector<std::string>& stateNames();
/// 1..5 for a state name, 0 for an unknown name.
int stateFromName(const std::string& name);

struct BehaviourEntry {
  int z = 1;       ///< state at k, 1..5
  int v = 0;       ///< input at k
  int z_next = 1;  ///< state at k+1, 1..5
  int w = 0;       ///< output at k
  double p = 0.0;  ///< L(z_next, w | z, v)
};

class Automaton {
 public:
  Automaton() = default;
  /// Validates: sizes >= 1, states in 1..5, v and w in range, p in [0, 1] and finite, no
  /// duplicates, sum over (z', w) of L(. | z, v) = 1 within 1e-6 for every (z, v), P(z0) has
  /// five values in [0, 1] summing to 1 within 1e-6. std::invalid_argument naming the entry.
  Automaton(int inputs, int outputs, const std::vector<BehaviourEntry>& entries,
            std::vector<double> initial);

  int inputs() const { return inputs_; }
  int outputs() const { return outputs_; }
  const std::vector<double>& initial() const { return initial_; }
  std::vector<BehaviourEntry> entries() const;  ///< sorted by (z, v, w, z_next)
  std::size_t entryCount() const { return count_; }
  double L(int z_next, int w, int z, int v) const;
  /// Entries (z_next, p) of L(., w | z, v); nullptr if there are none.
  const std::vector<std::pair<int, double>>* find(int z, int v, int w) const;
  /// T(z' | z, v) = sum_w L(z', w | z, v), index z' - 1.
  const std::vector<double>& transition(int z, int v) const;
  /// True if some z has an entry for (v, w).
  bool produces(int v, int w) const;

 private:
  std::size_t row(int z, int v) const { return static_cast<std::size_t>((z - 1) * inputs_ + v); }
  int inputs_ = 1;
  int outputs_ = 1;
  std::size_t count_ = 0;
  std::vector<double> initial_;
  std::vector<std::map<int, std::vector<std::pair<int, double>>>> rows_;  // (z, v) -> w -> ...
  std::vector<std::vector<double>> transition_;                           // (z, v) -> z'
};

enum class StepStatus { kOk, kUninformative, kInconsistent };
const char* stepStatusName(StepStatus s);

struct ObserverOptions {
  double floor = 0.0;               ///< smoothing floor eps in [0, 1)
  double possible_threshold = 0.0;  ///< possibleStates(): P > threshold
};

class Observer {
 public:
  /// Starts from P(z0) of the automaton (kept by reference: it must outlive the observer).
  explicit Observer(const Automaton& automaton, ObserverOptions options = {});
  void reset();                              ///< back to P(z0)
  void reset(const std::vector<double>& p);  ///< any 5 non-negative values, normalised
  /// One prediction/correction step with input v (0 .. N_v-1) and output w (-1 = missing).
  /// Out-of-range v or w throw std::invalid_argument.
  StepStatus step(int v, int w);

  const std::vector<double>& predicted() const { return p_; }        ///< P(z_{k+1} | k), index z-1
  const std::vector<double>& filtered() const { return filtered_; }  ///< P(z_k | k)
  int mostProbable() const;                 ///< argmax of predicted(), state id 1..5
  int mostProbableFiltered() const;         ///< argmax of filtered()
  std::vector<int> possibleStates() const;  ///< ids with predicted() > possible_threshold
  StepStatus lastStatus() const { return last_; }
  std::size_t steps() const { return steps_; }
  std::size_t inconsistentSteps() const { return inconsistent_; }
  std::size_t uninformativeSteps() const { return uninformative_; }

 private:
  const Automaton* a_;
  ObserverOptions o_;
  std::vector<double> p_, filtered_;
  StepStatus last_ = StepStatus::kOk;
  std::size_t steps_ = 0, inconsistent_ = 0, uninformative_ = 0;
};

/// Quantisers of one indicator in the model file.
struct FeatureQuantiser {
  std::string name;
  Quantiser quantiser;
};

/// The model file: quantisers + automaton + how it was trained.
class SemanticModel {
 public:
  SemanticModel() = default;
  /// Checks consistency (N_w = product of the feature levels, N_v = motion inputs).
  SemanticModel(std::vector<FeatureQuantiser> features, MotionQuantiser motion, Automaton automaton,
                std::map<std::string, std::string> provenance);

  /// Loads and validates a model file; errors are orchard_common::DataFileError naming the
  /// file, the field and the value.
  static SemanticModel loadFile(const std::string& path);
  static SemanticModel loadString(const std::string& text, const std::string& source);
  /// YAML text; `header` lines are written as comments at the top.
  std::string toYaml(const std::vector<std::string>& header = {}) const;
  /// Writes toYaml(header); std::runtime_error naming the file if it cannot be written.
  void saveFile(const std::string& path, const std::vector<std::string>& header = {}) const;

  const std::vector<FeatureQuantiser>& features() const { return features_; }
  std::vector<std::string> featureNames() const;
  const MotionQuantiser& motion() const { return motion_; }
  const Automaton& automaton() const { return automaton_; }
  const OutputAlphabet& alphabet() const { return alphabet_; }
  const std::map<std::string, std::string>& provenance() const { return provenance_; }

  /// Per-feature levels of a frame in the model's feature order (-1 for NaN).
  std::vector<int> levels(const std::vector<double>& frame) const;
  /// Output symbol w of a frame in the model's feature order; -1 if a feature is NaN.
  int outputSymbol(const std::vector<double>& frame) const;
  /// Indices into a caller's feature list for the model's features, in model order; throws
  /// std::invalid_argument naming a model feature the caller does not provide.
  std::vector<std::size_t> featureIndices(const std::vector<std::string>& caller_names) const;
  int inputSymbol(double speed, double yaw_rate) const { return motion_.quantise(speed, yaw_rate); }

 private:
  std::vector<FeatureQuantiser> features_;
  MotionQuantiser motion_;
  Automaton automaton_;
  OutputAlphabet alphabet_;
  std::map<std::string, std::string> provenance_;
};

}  // namespace orchard_semantic
