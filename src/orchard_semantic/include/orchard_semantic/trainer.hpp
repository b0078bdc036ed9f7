// Training of the semantic model (SPEC.md section 4, "Training") and the two baselines the
// benchmark compares the automaton with.
//
// Samples: (t, indicator vector y, speed, yaw rate, label) in time order; label 0 = unlabelled
// (left out of the counts). A time step back or a gap longer than TrainerOptions::max_gap
// starts a new sequence (no transition is counted across it).
// Training:
//  1. one quantiser per feature, designed on the labelled samples (quantiser.hpp);
//  2. the motion quantiser is given (TrainerOptions::motion);
//  3. L from frequency counts with additive (Lidstone) smoothing, over the output symbols seen
//     in training (W_seen; a symbol never seen is uninformative for the observer):
//     - kFactorised (default): L(z', w | z, v) = T(z' | z, v) O(w | z) with
//       T = (n(z, v, z') + 5 a_T T0(z' | z)) / (n(z, v) + 5 a_T)   (additive smoothing towards
//       T0(z' | z) = (n(z, ., z') + a_T) / (n(z, .) + 5 a_T), the counts pooled over v, so an
//       input rarely or never seen in a state keeps that state's dynamics),
//       O = (n(z, w) + a_O) / (n(z) + |W_seen| a_O)
//       (the output at k depends on z_k only, the transition on z_k and v_k);
//     - kJoint: L = (n(z, v, z', w) + a) / (n(z, v) + 5 |W_seen| a), a = a_O.
//     P(z0) = the label frequencies, Lidstone-smoothed with a_T.
// CSV formats:
//  - samples: header `t,label,<feature names...>,speed,yaw_rate`; label = a state name, an id
//    1..5, or empty (unlabelled); feature values may be `nan` (missing);
//  - intervals: header `start,end,label`, label a state name or id; intervals must not overlap.
// Errors name the file, the line and the offending value (std::runtime_error).
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "orchard_semantic/automaton.hpp"
#include "orchard_semantic/quantiser.hpp"

namespace orchard_semantic {

struct Sample {
  double t = 0.0;
  std::vector<double> features;  ///< in SampleSet::features order
  double speed = 0.0;            ///< m/s
  double yaw_rate = 0.0;         ///< rad/s
  int label = 0;                 ///< 1..5, 0 = unlabelled
};

struct SampleSet {
  std::vector<std::string> features;
  std::vector<Sample> samples;
  std::size_t labelled() const;
};

SampleSet readSamplesCsv(const std::string& path);

struct LabelInterval {
  double start = 0.0;
  double end = 0.0;  ///< the interval is [start, end)
  int label = 0;
};
std::vector<LabelInterval> readIntervalsCsv(const std::string& path);
/// Labels every sample whose time lies in an interval; samples outside all intervals become
/// unlabelled (0). Returns the number of labelled samples.
std::size_t applyLabels(SampleSet& set, const std::vector<LabelInterval>& intervals);

enum class LEstimator { kFactorised, kJoint };

struct TrainerOptions {
  QuantiserOptions quantiser;
  /// per-feature cap on the levels, overriding quantiser.max_levels (e.g. more levels for the
  /// one indicator whose boundaries differ between blocks); names must be features
  std::map<std::string, int> feature_max_levels;
  MotionQuantiser motion;
  LEstimator estimator = LEstimator::kFactorised;
  double transition_alpha = 1.0;  ///< a_T (> 0)
  double output_alpha = 0.5;      ///< a_O (> 0)
  double max_gap = 1.0;           ///< s; a longer gap starts a new sequence
  std::string source;             ///< where the samples came from, for the provenance
};

/// stage (e.g. "quantiser y_gp", "counts"), fraction of the whole training done in [0, 1].
using ProgressCallback = std::function<void(const std::string& stage, double fraction)>;

struct TrainingReport {
  std::vector<QuantiserDesign> quantisers;  ///< per feature
  std::size_t labelled = 0;
  std::size_t transitions = 0;
  std::size_t seen_symbols = 0;
};

/// Trains a model; std::invalid_argument for bad options, no labelled sample, or inconsistent
/// feature vectors. The provenance records options, counts and `source`.
SemanticModel train(const SampleSet& samples, const TrainerOptions& options,
                    const ProgressCallback& progress = {}, TrainingReport* report = nullptr);

/// Header lines saying how a trained model was made (from its provenance).
std::vector<std::string> trainingHeader(const SemanticModel& model);
/// model.saveFile(path, trainingHeader(model)).
void saveTrainedModel(const SemanticModel& model, const std::string& path);

/// The observer run over a sample set: the filtered most probable state P(z_k | k) per sample
/// (restarting from P(z0) at each sequence start, same rule as training). Frames are mapped by
/// feature name.
std::vector<int> classifySequence(const SemanticModel& model, const SampleSet& samples,
                                  ObserverOptions options = {}, double max_gap = 1.0);

/// Baseline 1: per-frame classifier on the quantised features without the transition model,
/// argmax_z P(z | w) = argmax_z pi(z) O(w | z) with O, pi counted on the training samples with
/// the same Lidstone smoothing; an unseen or missing w gives argmax pi.
class FrameClassifier {
 public:
  FrameClassifier(const SemanticModel& model, const SampleSet& training, double alpha = 0.5);
  int classify(const std::vector<double>& frame) const;  ///< frame in the model's order
  std::vector<int> classify(const SampleSet& samples) const;

 private:
  const SemanticModel* model_;
  std::vector<double> log_prior_;
  std::map<int, std::vector<double>> log_o_;  // w -> log O(w | z)
  std::vector<double> log_unseen_;            // log O of a seen-nowhere symbol per z
};

/// Baseline 2: naive Bayes on the continuous features with the per-state KDEs (Silverman
/// bandwidth, same as the quantiser design): argmax_z log pi(z) + sum_i log f_{z,i}(y_i);
/// missing (NaN) features are left out of the sum.
class KdeNaiveBayes {
 public:
  explicit KdeNaiveBayes(const SampleSet& training, std::size_t max_kde_samples = 1500);
  int classify(const std::vector<double>& frame) const;  ///< frame in the training order
  std::vector<int> classify(const SampleSet& samples) const;

 private:
  std::vector<std::string> features_;
  std::vector<double> log_prior_;
  std::vector<std::vector<Kde>> kde_;  // [state][feature]; empty for a state without samples
};

/// Fraction of labelled samples whose prediction equals the label.
double accuracy(const std::vector<int>& predicted, const SampleSet& samples);

}  // namespace orchard_semantic
