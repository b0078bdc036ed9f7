// Optimised quantisation of the semantic indicators (SPEC.md section 4, "Quantisation").
//
// Design of one indicator's quantiser from labelled samples:
//  1. a kernel density estimate f_c of the indicator for every state c that has samples
//     (Gaussian kernel, bandwidth by Silverman's rule of thumb
//     h = 0.9 min(sigma, IQR / 1.34) n^(-1/5); sigma alone when the IQR is 0, a small fraction
//     of the indicator's overall spread when the class is constant), evaluated in the log domain
//     so that the far tails are decided by the nearest kernel instead of underflowing to 0;
//  2. priors pi_c from the sample counts; the Bayes (minimum misclassification probability)
//     decision assigns x to argmax_c pi_c f_c(x). Level boundaries are the points where that
//     argmax changes: found on a uniform grid (QuantiserOptions::grid_points over the sample
//     range widened by 4 bandwidths) and refined by bisection on pi_a f_a - pi_b f_b;
//  3. merging: levels holding fewer than the minimum number of samples are merged into the
//     neighbour that increases the (empirical) misclassification least, then adjacent levels with
//     the same best class are merged, then, while there are more than max_levels levels, the
//     adjacent pair whose merge increases the misclassification least is merged (and same-class
//     neighbours this leaves are merged again). This keeps the
//     conditional distributions P(w | z) of the automaton small.
// Quantising: level index = number of boundaries <= x (levels 0 .. boundaries.size()).
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

namespace orchard_semantic {

/// Silverman's rule-of-thumb bandwidth of a Gaussian KDE; 0 for fewer than 2 samples or a
/// constant sample.
double silvermanBandwidth(std::vector<double> samples);

/// The finite values of `samples`, sorted and, if more than `max_samples`, thinned to
/// `max_samples` evenly spaced order statistics (keeps the shape of the distribution).
std::vector<double> thinEvenly(std::vector<double> samples, std::size_t max_samples);

/// One-dimensional Gaussian kernel density estimate.
class Kde {
 public:
  Kde() = default;
  /// `bandwidth` <= 0 selects Silverman's rule; `fallback_bandwidth` (> 0) is used when that
  /// rule gives 0 (constant sample). Throws std::invalid_argument for an empty sample.
  Kde(std::vector<double> samples, double bandwidth, double fallback_bandwidth);
  double bandwidth() const { return h_; }
  std::size_t size() const { return x_.size(); }
  double min() const { return x_.front(); }
  double max() const { return x_.back(); }
  /// log f(x); kernels beyond 8 bandwidths are neglected (relative error < 1e-14) except that
  /// the nearest sample always counts, so the result is finite everywhere.
  double logDensity(double x) const;
  double density(double x) const;

 private:
  std::vector<double> x_;  // sorted
  double h_ = 0.0;
};

struct QuantiserOptions {
  int grid_points = 2001;              ///< uniform search grid for the Bayes boundaries
  int max_levels = 4;                  ///< cap on the number of levels after merging (>= 1)
  double min_level_fraction = 0.01;    ///< a level needs this fraction of all samples ...
  std::size_t min_level_samples = 5;   ///< ... and at least this many samples
  std::size_t max_kde_samples = 1500;  ///< per class; larger samples are thinned (every k-th)
};

/// A level of a quantiser with its class masses (sample counts or probability masses).
struct QuantiserLevel {
  double lower = 0.0;        ///< -inf for the first level
  double upper = 0.0;        ///< +inf for the last level
  int best_class = -1;       ///< argmax of the masses (index into the class list), -1 if empty
  std::vector<double> mass;  ///< per class
  double total() const;
  double error() const;  ///< total - max mass: misclassified mass of the level
};

/// Bayes boundaries of argmax_c log_g[c](x) on [lo, hi]: uniform grid of `grid_points` points,
/// each change refined by bisection to |dx| <= 1e-9 (hi - lo). `region_class` (optional) gets
/// the winning class of each of the boundaries.size() + 1 regions.
std::vector<double> bayesBoundaries(const std::vector<std::function<double(double)>>& log_g,
                                    double lo, double hi, int grid_points,
                                    std::vector<int>* region_class = nullptr);

/// Merges levels (see the file comment, step 3). `levels` must be contiguous (levels[i].upper
/// == levels[i+1].lower) and carry masses of the same number of classes; `min_mass` is the
/// absolute minimum mass of a level. Returns the merged levels.
std::vector<QuantiserLevel> mergeLevels(std::vector<QuantiserLevel> levels, double min_mass,
                                        int max_levels);

/// Result of a design, for reports and tests.
struct QuantiserDesign {
  std::vector<double> bayes_boundaries;  ///< before merging
  std::vector<QuantiserLevel> levels;    ///< after merging, masses = training sample counts
  std::vector<double> bandwidths;        ///< per class (0 for a class without samples)
  double training_error = 0.0;  ///< fraction of training samples whose level's class differs
};

class Quantiser {
 public:
  Quantiser() = default;
  /// Boundaries must be finite and strictly increasing (std::invalid_argument otherwise).
  explicit Quantiser(std::vector<double> boundaries);

  /// Designs a quantiser from samples per class (index = class; empty classes allowed, NaNs
  /// ignored). Throws std::invalid_argument if no class has a sample or options are invalid.
  static Quantiser design(const std::vector<std::vector<double>>& samples_per_class,
                          const QuantiserOptions& options, QuantiserDesign* report = nullptr);

  int levels() const { return static_cast<int>(boundaries_.size()) + 1; }
  const std::vector<double>& boundaries() const { return boundaries_; }
  /// Level of x; -1 for NaN (a missing indicator).
  int quantise(double x) const;

 private:
  std::vector<double> boundaries_;
};

/// Quantiser of the motion input v: |speed| and |yaw rate| levels, v = s + n_s * r.
struct MotionQuantiser {
  std::vector<double> speed_boundaries{0.2};      ///< m/s on |speed|
  std::vector<double> yaw_rate_boundaries{0.15};  ///< rad/s on |yaw rate|
  int inputs() const;
  /// v in [0, inputs()); NaN speed or yaw rate count as 0 (stopped / straight).
  int quantise(double speed, double yaw_rate) const;
};

/// Mixed-radix combination of per-feature levels into one output symbol
/// w = l_0 + r_0 (l_1 + r_1 (l_2 + ...)).
class OutputAlphabet {
 public:
  static constexpr long kMaxSize = 65536;  ///< larger alphabets are refused
  OutputAlphabet() = default;
  /// Radices (levels per feature) >= 1; throws std::invalid_argument beyond kMaxSize.
  explicit OutputAlphabet(std::vector<int> radices);
  int size() const { return size_; }
  const std::vector<int>& radices() const { return radices_; }
  /// Symbol of per-feature levels; -1 if any level is -1 (missing); out of range throws.
  int combine(const std::vector<int>& levels) const;
  std::vector<int> split(int w) const;

 private:
  std::vector<int> radices_;
  int size_ = 1;
};

}  // namespace orchard_semantic
