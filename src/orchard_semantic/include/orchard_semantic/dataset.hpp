// Training samples made exactly the way the semantic nodelet (nodelets/semantic_nodelet.cpp)
// makes its frames, so that the trained transition model matches what the observer sees:
//  - one sample per laser scan (37.5 Hz on the LMS-200);
//  - the indicators of computeIndicators(scan, cloud, pose) (perception only) with the LATEST
//  stereo cloud
//    (already in base_link) when |t_scan - t_cloud| <= cloud_max_age (0.3 s), else no cloud;
//  - the latest pose (base_link in `map`, with speed and yaw rate); a scan before the first pose
//    or more than pose_max_age (0.5 s) after it gives no sample (the nodelet skips it too);
//  - the latest label (0 = unlabelled if none, or if older than label_max_age).
// Inputs are fed in time order (stamps in seconds); ROS-free.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "orchard_semantic/indicators.hpp"
#include "orchard_semantic/trainer.hpp"

namespace orchard_semantic {

struct DatasetOptions {
  IndicatorParams indicators;
  double cloud_max_age = 0.3;  ///< s, the nodelet's ~cloud_max_age
  double pose_max_age = 0.5;   ///< s, the nodelet's ~pose_max_age
  /// s; a label older than this labels nothing (the simulator publishes labels at 50 Hz).
  double label_max_age = 1.0;
  /// Throws std::invalid_argument naming the field and value.
  void validate() const;
};

struct DatasetStats {
  std::size_t scans = 0;               ///< scans offered
  std::size_t samples = 0;             ///< samples made
  std::size_t skipped_no_pose = 0;     ///< scans before the first pose
  std::size_t skipped_stale_pose = 0;  ///< pose older than pose_max_age
  std::size_t without_cloud = 0;       ///< samples made without a fresh cloud
  std::size_t unlabelled = 0;          ///< samples with label 0
  double compute_seconds = 0.0;        ///< wall time inside computeIndicators (all samples)
  double compute_max_seconds = 0.0;    ///< longest single computeIndicators call
};

class DatasetBuilder {
 public:
  explicit DatasetBuilder(DatasetOptions options = {});

  void addCloud(double stamp, std::vector<Eigen::Vector3f> cloud_base);
  void addPose(double stamp, const Pose2& pose, double speed, double yaw_rate);
  /// label 0..5 (0 = unlabelled); std::invalid_argument otherwise.
  void addLabel(double stamp, int label);
  /// Makes the sample of this scan (appended to samples()) or nothing (no / stale pose).
  /// Returns the sample made, if any.
  std::optional<Sample> addScan(double stamp, const PlanarScan& scan);

  const SampleSet& samples() const { return set_; }
  const DatasetStats& stats() const { return stats_; }
  const DatasetOptions& options() const { return o_; }
  /// The indicators of the last sample made.
  const IndicatorFrame& lastFrame() const { return last_; }

 private:
  DatasetOptions o_;
  SampleSet set_;
  DatasetStats stats_;
  IndicatorFrame last_;
  WallMemory memory_;
  std::vector<Eigen::Vector3f> cloud_;
  std::optional<double> cloud_stamp_, pose_stamp_, label_stamp_;
  Pose2 pose_;
  double speed_ = 0.0, yaw_rate_ = 0.0;
  int label_ = 0;
};

/// Writes the samples CSV of trainer.hpp (t,label,<features>,speed,yaw_rate; label as a state
/// name, empty if unlabelled; NaN and +-Inf as `nan` (missing); numbers with 9 significant digits,
/// times with microseconds). std::runtime_error naming the file if it cannot be written.
void writeSamplesCsv(const SampleSet& set, const std::string& path);

/// The subset of `set` with the named features (in that order); std::invalid_argument naming
/// a feature the set does not have.
SampleSet selectFeatures(const SampleSet& set, const std::vector<std::string>& names);

/// Reads several samples CSVs (same features in the same order) into one set; the times of each
/// file after the first are shifted to start `separation` s after the previous file's last
/// sample, so that no transition is counted across files (separation > the trainer's max_gap).
/// std::runtime_error naming the file whose header differs.
SampleSet readSamplesCsvs(const std::vector<std::string>& paths, double separation = 100.0);

/// Scores of a classifier on labelled samples (evaluate_semantic, scripts/benchmark).
struct ClassifierScores {
  std::size_t frames = 0;  ///< labelled samples scored
  std::size_t correct = 0;
  double accuracy() const { return frames ? static_cast<double>(correct) / frames : 0.0; }
  /// confusion[true - 1][predicted - 1], states 1..5 (predictions outside 1..5 are not counted).
  std::vector<std::vector<std::size_t>> confusion =
      std::vector<std::vector<std::size_t>>(5, std::vector<std::size_t>(5, 0));
  /// Recall of state z (index z - 1); NaN for a state without labelled samples.
  std::vector<double> recall() const;
  // State changes: at a true label change (labelled -> another label, within a sequence) the
  // delay is the time from the change to the first sample whose prediction equals the new label
  // and stays equal for `hold` s (or until the true label changes again, if sooner). A change
  // whose new label is never held so within its true segment is a miss.
  std::size_t changes = 0;
  std::size_t detected = 0;
  std::vector<double> delays;  ///< s, one per detected change
  double meanDelay() const;    ///< NaN without a detected change
  double maxDelay() const;     ///< NaN without a detected change
  /// Adds another run's scores (confusion, counts, delays).
  void add(const ClassifierScores& other);
};

/// Scores `predicted` (one state per sample) against the labels of `samples`. A time step back
/// or a gap > max_gap starts a new sequence (no change is counted across it).
ClassifierScores scorePredictions(const std::vector<int>& predicted, const SampleSet& samples,
                                  double hold = 0.5, double max_gap = 1.0);

}  // namespace orchard_semantic
