#include "orchard_semantic/dataset.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "orchard_semantic/automaton.hpp"

namespace orchard_semantic {

namespace {
void requirePositive(const char* field, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string("DatasetOptions.") + field + " = " + std::to_string(v) +
                                ": must be finite and > 0");
  }
}

std::string num(double x, int digits) {
  if (!std::isfinite(x)) return "nan";  // readSamplesCsv takes nan as missing, not inf
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}
}  // namespace

void DatasetOptions::validate() const {
  indicators.validate();
  requirePositive("cloud_max_age", cloud_max_age);
  requirePositive("pose_max_age", pose_max_age);
  requirePositive("label_max_age", label_max_age);
}

DatasetBuilder::DatasetBuilder(DatasetOptions options)
    : o_(std::move(options)), memory_(o_.indicators) {
  o_.validate();
  set_.features = IndicatorFrame::names();
}

void DatasetBuilder::addCloud(double stamp, std::vector<Eigen::Vector3f> cloud_base) {
  // The nodelet keeps the finite points only.
  cloud_base.erase(std::remove_if(cloud_base.begin(), cloud_base.end(),
                                  [](const Eigen::Vector3f& p) { return !p.allFinite(); }),
                   cloud_base.end());
  cloud_ = std::move(cloud_base);
  cloud_stamp_ = stamp;
}

void DatasetBuilder::addPose(double stamp, const Pose2& pose, double speed, double yaw_rate) {
  pose_ = pose;
  speed_ = speed;
  yaw_rate_ = yaw_rate;
  pose_stamp_ = stamp;
}

void DatasetBuilder::addLabel(double stamp, int label) {
  if (label < 0 || label > kNumStates) {
    throw std::invalid_argument("DatasetBuilder::addLabel: label " + std::to_string(label) +
                                " at t = " + std::to_string(stamp) + " is not in 0..5");
  }
  label_ = label;
  label_stamp_ = stamp;
}

std::optional<Sample> DatasetBuilder::addScan(double stamp, const PlanarScan& scan) {
  ++stats_.scans;
  if (!pose_stamp_) {
    ++stats_.skipped_no_pose;
    return std::nullopt;
  }
  if (stamp - *pose_stamp_ > o_.pose_max_age) {
    ++stats_.skipped_stale_pose;
    return std::nullopt;
  }
  static const std::vector<Eigen::Vector3f> kNoCloud;
  const bool cloud_fresh = cloud_stamp_ && std::abs(stamp - *cloud_stamp_) <= o_.cloud_max_age;
  if (!cloud_fresh) ++stats_.without_cloud;
  const auto t0 = std::chrono::steady_clock::now();
  last_ = computeIndicators(scan, cloud_fresh ? cloud_ : kNoCloud, pose_, o_.indicators, &memory_,
                            stamp);
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats_.compute_seconds += dt;
  stats_.compute_max_seconds = std::max(stats_.compute_max_seconds, dt);
  Sample s;
  s.t = stamp;
  s.features = last_.values();
  s.speed = speed_;
  s.yaw_rate = yaw_rate_;
  s.label = (label_stamp_ && stamp - *label_stamp_ <= o_.label_max_age) ? label_ : 0;
  if (s.label == 0) ++stats_.unlabelled;
  set_.samples.push_back(s);
  ++stats_.samples;
  return s;
}

void writeSamplesCsv(const SampleSet& set, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write the samples file " + path);
  out << "t,label";
  for (const auto& f : set.features) out << ',' << f;
  out << ",speed,yaw_rate\n";
  for (const auto& s : set.samples) {
    char t[64];
    std::snprintf(t, sizeof t, "%.6f", s.t);
    out << t << ',';
    if (s.label >= 1 && s.label <= kNumStates) {
      out << stateNames()[static_cast<std::size_t>(s.label - 1)];
    }
    for (double x : s.features) out << ',' << num(x, 9);
    out << ',' << num(s.speed, 9) << ',' << num(s.yaw_rate, 9) << '\n';
  }
  out.flush();
  if (!out) throw std::runtime_error("error writing the samples file " + path);
}

SampleSet selectFeatures(const SampleSet& set, const std::vector<std::string>& names) {
  std::vector<std::size_t> idx;
  for (const auto& n : names) {
    const auto it = std::find(set.features.begin(), set.features.end(), n);
    if (it == set.features.end()) {
      std::string have;
      for (const auto& f : set.features) have += (have.empty() ? "" : ", ") + f;
      throw std::invalid_argument("feature '" + n + "' is not in the samples (they have " + have +
                                  ")");
    }
    idx.push_back(static_cast<std::size_t>(it - set.features.begin()));
  }
  SampleSet out;
  out.features = names;
  out.samples.reserve(set.samples.size());
  for (const auto& s : set.samples) {
    Sample c = s;
    c.features.clear();
    for (std::size_t i : idx) c.features.push_back(s.features[i]);
    out.samples.push_back(std::move(c));
  }
  return out;
}

SampleSet readSamplesCsvs(const std::vector<std::string>& paths, double separation) {
  if (paths.empty()) throw std::runtime_error("no samples file given");
  SampleSet all;
  double end = 0.0;
  for (std::size_t k = 0; k < paths.size(); ++k) {
    SampleSet s = readSamplesCsv(paths[k]);
    if (k == 0) {
      all.features = s.features;
    } else if (s.features != all.features) {
      std::string a, b;
      for (const auto& f : all.features) a += (a.empty() ? "" : ",") + f;
      for (const auto& f : s.features) b += (b.empty() ? "" : ",") + f;
      throw std::runtime_error(paths[k] + ": features " + b + " differ from " + paths[0] + ": " +
                               a);
    }
    if (s.samples.empty()) continue;
    const double shift = all.samples.empty() ? 0.0 : end + separation - s.samples.front().t;
    for (auto& x : s.samples) {
      x.t += shift;
      all.samples.push_back(std::move(x));
    }
    end = all.samples.back().t;
  }
  return all;
}

std::vector<double> ClassifierScores::recall() const {
  std::vector<double> r(kNumStates, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t z = 0; z < kNumStates; ++z) {
    std::size_t n = 0;
    for (std::size_t c : confusion[z]) n += c;
    if (n > 0) r[z] = static_cast<double>(confusion[z][z]) / static_cast<double>(n);
  }
  return r;
}

double ClassifierScores::meanDelay() const {
  if (delays.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0.0;
  for (double d : delays) s += d;
  return s / static_cast<double>(delays.size());
}

double ClassifierScores::maxDelay() const {
  if (delays.empty()) return std::numeric_limits<double>::quiet_NaN();
  return *std::max_element(delays.begin(), delays.end());
}

void ClassifierScores::add(const ClassifierScores& o) {
  frames += o.frames;
  correct += o.correct;
  for (std::size_t i = 0; i < kNumStates; ++i) {
    for (std::size_t j = 0; j < kNumStates; ++j) confusion[i][j] += o.confusion[i][j];
  }
  changes += o.changes;
  detected += o.detected;
  delays.insert(delays.end(), o.delays.begin(), o.delays.end());
}

ClassifierScores scorePredictions(const std::vector<int>& predicted, const SampleSet& set,
                                  double hold, double max_gap) {
  if (predicted.size() != set.samples.size()) {
    throw std::invalid_argument("scorePredictions: " + std::to_string(predicted.size()) +
                                " predictions for " + std::to_string(set.samples.size()) +
                                " samples");
  }
  const auto& s = set.samples;
  const std::size_t n = s.size();
  ClassifierScores sc;
  for (std::size_t k = 0; k < n; ++k) {
    if (s[k].label < 1 || s[k].label > kNumStates) continue;
    ++sc.frames;
    if (predicted[k] == s[k].label) ++sc.correct;
    if (predicted[k] >= 1 && predicted[k] <= kNumStates) {
      ++sc.confusion[static_cast<std::size_t>(s[k].label - 1)]
                    [static_cast<std::size_t>(predicted[k] - 1)];
    }
  }
  auto continues = [&](std::size_t k) {  // sample k continues the sequence of k - 1
    return s[k].t >= s[k - 1].t && s[k].t - s[k - 1].t <= max_gap;
  };
  for (std::size_t k = 1; k < n; ++k) {
    const int z = s[k].label;
    if (z < 1 || s[k - 1].label < 1 || z == s[k - 1].label || !continues(k)) continue;
    ++sc.changes;
    // End of the true segment [k, end).
    std::size_t end = k + 1;
    while (end < n && s[end].label == z && continues(end)) ++end;
    for (std::size_t j = k; j < end; ++j) {
      if (predicted[j] != z) continue;
      const double until = std::min(s[j].t + hold, s[end - 1].t);
      std::size_t m = j;
      while (m < end && s[m].t <= until && predicted[m] == z) ++m;
      if (m == end || s[m].t > until) {
        ++sc.detected;
        sc.delays.push_back(s[j].t - s[k].t);
        break;
      }
      j = m;  // predicted[m] != z: look on after it
    }
  }
  return sc;
}

}  // namespace orchard_semantic
