#include "orchard_semantic/quantiser.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace orchard_semantic {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kLogSqrt2Pi = 0.91893853320467274178;  // log(sqrt(2 pi))

double quantileSorted(const std::vector<double>& s, double q) {
  const double pos = q * static_cast<double>(s.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  if (i + 1 >= s.size()) return s.back();
  return s[i] * (1.0 - f) + s[i + 1] * f;
}

std::vector<double> finiteOnly(const std::vector<double>& v) {
  std::vector<double> out;
  out.reserve(v.size());
  for (double x : v) {
    if (std::isfinite(x)) out.push_back(x);
  }
  return out;
}
}  // namespace

std::vector<double> thinEvenly(std::vector<double> samples, std::size_t max_samples) {
  std::vector<double> s = finiteOnly(samples);
  std::sort(s.begin(), s.end());
  if (max_samples == 0 || s.size() <= max_samples) return s;
  std::vector<double> thin;
  thin.reserve(max_samples);
  const double stride = static_cast<double>(s.size()) / static_cast<double>(max_samples);
  for (std::size_t k = 0; k < max_samples; ++k) {
    thin.push_back(s[static_cast<std::size_t>((static_cast<double>(k) + 0.5) * stride)]);
  }
  return thin;
}

double silvermanBandwidth(std::vector<double> s) {
  if (s.size() < 2) return 0.0;
  std::sort(s.begin(), s.end());
  const double n = static_cast<double>(s.size());
  const double mean = std::accumulate(s.begin(), s.end(), 0.0) / n;
  double ss = 0.0;
  for (double x : s) ss += (x - mean) * (x - mean);
  const double sigma = std::sqrt(ss / (n - 1.0));
  const double iqr = quantileSorted(s, 0.75) - quantileSorted(s, 0.25);
  double spread = sigma;
  if (iqr > 0.0) spread = std::min(sigma, iqr / 1.34);
  return 0.9 * spread * std::pow(n, -0.2);
}

Kde::Kde(std::vector<double> samples, double bandwidth, double fallback_bandwidth)
    : x_(finiteOnly(samples)) {
  if (x_.empty()) throw std::invalid_argument("Kde: no finite sample");
  std::sort(x_.begin(), x_.end());
  h_ = bandwidth > 0.0 ? bandwidth : silvermanBandwidth(x_);
  if (!(h_ > 0.0)) h_ = fallback_bandwidth;
  if (!(h_ > 0.0) || !std::isfinite(h_)) {
    throw std::invalid_argument("Kde: bandwidth must be positive, got " + std::to_string(h_));
  }
}

double Kde::logDensity(double x) const {
  const double reach = 8.0 * h_;
  auto lo = std::lower_bound(x_.begin(), x_.end(), x - reach);
  auto hi = std::upper_bound(x_.begin(), x_.end(), x + reach);
  const double norm = -std::log(static_cast<double>(x_.size()) * h_) - kLogSqrt2Pi;
  if (lo == hi) {
    // No kernel within reach: the nearest sample dominates the sum.
    double d = kInf;
    if (lo != x_.end()) d = std::min(d, std::abs(*lo - x));
    if (lo != x_.begin()) d = std::min(d, std::abs(*(lo - 1) - x));
    const double u = d / h_;
    return norm - 0.5 * u * u;
  }
  // All exponents within reach are >= -32, so a plain sum cannot underflow.
  double sum = 0.0;
  for (auto it = lo; it != hi; ++it) {
    const double u = (*it - x) / h_;
    sum += std::exp(-0.5 * u * u);
  }
  return norm + std::log(sum);
}

double Kde::density(double x) const { return std::exp(logDensity(x)); }

double QuantiserLevel::total() const { return std::accumulate(mass.begin(), mass.end(), 0.0); }

double QuantiserLevel::error() const {
  if (mass.empty()) return 0.0;
  return total() - *std::max_element(mass.begin(), mass.end());
}

std::vector<double> bayesBoundaries(const std::vector<std::function<double(double)>>& log_g,
                                    double lo, double hi, int grid_points,
                                    std::vector<int>* region_class) {
  if (log_g.empty()) throw std::invalid_argument("bayesBoundaries: no class");
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) {
    throw std::invalid_argument("bayesBoundaries: need a finite range lo < hi");
  }
  if (grid_points < 2) throw std::invalid_argument("bayesBoundaries: grid_points must be >= 2");
  auto argmax = [&](double x) {
    int best = 0;
    double best_v = -kInf;
    for (std::size_t c = 0; c < log_g.size(); ++c) {
      const double v = log_g[c](x);
      if (v > best_v) {
        best_v = v;
        best = static_cast<int>(c);
      }
    }
    return best;
  };
  const double step = (hi - lo) / (grid_points - 1);
  const double tol = 1e-9 * (hi - lo);
  std::vector<double> boundaries;
  std::vector<int> classes;
  double x_prev = lo;
  int c_prev = argmax(lo);
  classes.push_back(c_prev);
  for (int i = 1; i < grid_points; ++i) {
    const double x = i + 1 == grid_points ? hi : lo + step * i;
    const int c = argmax(x);
    if (c != c_prev) {
      // d(x) = log g_a - log g_b is >= 0 at x_prev and < 0 at x: bisect the sign change.
      const auto& ga = log_g[static_cast<std::size_t>(c_prev)];
      const auto& gb = log_g[static_cast<std::size_t>(c)];
      double a = x_prev, b = x;
      while (b - a > tol) {
        const double m = 0.5 * (a + b);
        if (ga(m) - gb(m) >= 0.0) {
          a = m;
        } else {
          b = m;
        }
      }
      boundaries.push_back(0.5 * (a + b));
      classes.push_back(c);
    }
    x_prev = x;
    c_prev = c;
  }
  if (region_class) *region_class = classes;
  return boundaries;
}

namespace {
QuantiserLevel mergedPair(const QuantiserLevel& a, const QuantiserLevel& b) {
  QuantiserLevel m;
  m.lower = a.lower;
  m.upper = b.upper;
  m.mass.resize(a.mass.size());
  for (std::size_t c = 0; c < a.mass.size(); ++c) m.mass[c] = a.mass[c] + b.mass[c];
  m.best_class = -1;
  if (m.total() > 0.0) {
    m.best_class =
        static_cast<int>(std::max_element(m.mass.begin(), m.mass.end()) - m.mass.begin());
  }
  return m;
}

double mergeCost(const std::vector<QuantiserLevel>& lv, std::size_t i) {
  return mergedPair(lv[i], lv[i + 1]).error() - lv[i].error() - lv[i + 1].error();
}

void mergeAt(std::vector<QuantiserLevel>& lv, std::size_t i) {
  lv[i] = mergedPair(lv[i], lv[i + 1]);
  lv.erase(lv.begin() + static_cast<std::ptrdiff_t>(i) + 1);
}
}  // namespace

std::vector<QuantiserLevel> mergeLevels(std::vector<QuantiserLevel> lv, double min_mass,
                                        int max_levels) {
  if (max_levels < 1) throw std::invalid_argument("mergeLevels: max_levels must be >= 1");
  if (lv.empty()) return lv;
  for (std::size_t i = 0; i + 1 < lv.size(); ++i) {
    if (lv[i].upper != lv[i + 1].lower || lv[i].mass.size() != lv[i + 1].mass.size()) {
      throw std::invalid_argument("mergeLevels: levels must be contiguous with equal classes");
    }
  }
  for (auto& l : lv) {
    l.best_class = -1;
    if (l.total() > 0.0) {
      l.best_class =
          static_cast<int>(std::max_element(l.mass.begin(), l.mass.end()) - l.mass.begin());
    }
  }
  // (a) levels with too little mass, smallest first, into the cheaper neighbour (ties: the
  // lighter neighbour).
  while (lv.size() > 1) {
    std::size_t small = lv.size();
    for (std::size_t i = 0; i < lv.size(); ++i) {
      if (lv[i].total() < min_mass && (small == lv.size() || lv[i].total() < lv[small].total())) {
        small = i;
      }
    }
    if (small == lv.size()) break;
    std::size_t pair;  // merge lv[pair], lv[pair + 1]
    if (small == 0) {
      pair = 0;
    } else if (small + 1 == lv.size()) {
      pair = small - 1;
    } else {
      const double cl = mergeCost(lv, small - 1), cr = mergeCost(lv, small);
      if (cl < cr || (cl == cr && lv[small - 1].total() <= lv[small + 1].total())) {
        pair = small - 1;
      } else {
        pair = small;
      }
    }
    mergeAt(lv, pair);
  }
  // (b) adjacent levels with the same best class (no loss for the Bayes decision).
  auto mergeSameClass = [&lv] {
    for (std::size_t i = 0; i + 1 < lv.size();) {
      if (lv[i].best_class == lv[i + 1].best_class) {
        mergeAt(lv, i);
      } else {
        ++i;
      }
    }
  };
  mergeSameClass();
  // (c) the level cap: cheapest adjacent merge first (ties: the lighter pair).
  while (static_cast<int>(lv.size()) > max_levels) {
    std::size_t best = 0;
    double best_cost = kInf, best_total = kInf;
    for (std::size_t i = 0; i + 1 < lv.size(); ++i) {
      const double c = mergeCost(lv, i);
      const double t = lv[i].total() + lv[i + 1].total();
      if (c < best_cost - 1e-12 || (std::abs(c - best_cost) <= 1e-12 && t < best_total)) {
        best = i;
        best_cost = c;
        best_total = t;
      }
    }
    mergeAt(lv, best);
  }
  mergeSameClass();  // a capped merge may leave two neighbours of the same class
  return lv;
}

Quantiser::Quantiser(std::vector<double> boundaries) : boundaries_(std::move(boundaries)) {
  for (std::size_t i = 0; i < boundaries_.size(); ++i) {
    if (!std::isfinite(boundaries_[i])) {
      throw std::invalid_argument("Quantiser: boundary " + std::to_string(i) + " is not finite");
    }
    if (i > 0 && !(boundaries_[i] > boundaries_[i - 1])) {
      throw std::invalid_argument("Quantiser: boundaries must be strictly increasing (index " +
                                  std::to_string(i) + ")");
    }
  }
}

int Quantiser::quantise(double x) const {
  if (std::isnan(x)) return -1;
  return static_cast<int>(std::upper_bound(boundaries_.begin(), boundaries_.end(), x) -
                          boundaries_.begin());
}

Quantiser Quantiser::design(const std::vector<std::vector<double>>& samples_per_class,
                            const QuantiserOptions& o, QuantiserDesign* report) {
  if (o.grid_points < 2 || o.max_levels < 1 || !(o.min_level_fraction >= 0.0) ||
      o.max_kde_samples < 2) {
    throw std::invalid_argument("Quantiser::design: invalid options");
  }
  const std::size_t nc = samples_per_class.size();
  std::vector<std::vector<double>> clean(nc);
  double total = 0.0, lo = kInf, hi = -kInf;
  for (std::size_t c = 0; c < nc; ++c) {
    clean[c] = finiteOnly(samples_per_class[c]);
    total += static_cast<double>(clean[c].size());
    for (double x : clean[c]) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  }
  if (total == 0.0) throw std::invalid_argument("Quantiser::design: no finite sample");
  // Fallback bandwidth for a constant class: 1 % of the overall spread (or of |x| when every
  // sample is the same value).
  const double spread = hi > lo ? hi - lo : std::max(1.0, std::abs(lo));
  const double fallback = 0.01 * spread;

  std::vector<Kde> kdes(nc);
  std::vector<double> log_prior(nc, -kInf), bandwidths(nc, 0.0);
  std::vector<std::function<double(double)>> log_g;
  std::vector<std::size_t> class_of;  // log_g index -> class
  double max_h = 0.0;
  for (std::size_t c = 0; c < nc; ++c) {
    if (clean[c].empty()) continue;
    const std::vector<double> s = thinEvenly(clean[c], o.max_kde_samples);
    kdes[c] = Kde(s, silvermanBandwidth(clean[c]), fallback);  // h from the full sample
    bandwidths[c] = kdes[c].bandwidth();
    max_h = std::max(max_h, kdes[c].bandwidth());
    log_prior[c] = std::log(static_cast<double>(clean[c].size()) / total);
    const Kde* k = &kdes[c];
    const double lp = log_prior[c];
    log_g.push_back([k, lp](double x) { return lp + k->logDensity(x); });
    class_of.push_back(c);
  }
  std::vector<double> bayes;
  std::vector<int> region;
  if (log_g.size() > 1) {
    bayes = bayesBoundaries(log_g, lo - 4.0 * max_h, hi + 4.0 * max_h, o.grid_points, &region);
  }
  // Levels with the training counts as masses.
  std::vector<QuantiserLevel> levels(bayes.size() + 1);
  for (std::size_t i = 0; i < levels.size(); ++i) {
    levels[i].lower = i == 0 ? -kInf : bayes[i - 1];
    levels[i].upper = i == bayes.size() ? kInf : bayes[i];
    levels[i].mass.assign(nc, 0.0);
  }
  const Quantiser raw(bayes);
  for (std::size_t c = 0; c < nc; ++c) {
    for (double x : clean[c]) levels[static_cast<std::size_t>(raw.quantise(x))].mass[c] += 1.0;
  }
  const double min_mass =
      std::max(o.min_level_fraction * total, static_cast<double>(o.min_level_samples));
  levels = mergeLevels(levels, min_mass, o.max_levels);
  std::vector<double> b;
  for (std::size_t i = 1; i < levels.size(); ++i) b.push_back(levels[i].lower);
  Quantiser q(b);
  if (report) {
    report->bayes_boundaries = bayes;
    report->levels = levels;
    report->bandwidths = bandwidths;
    double err = 0.0;
    for (const auto& l : levels) err += l.error();
    report->training_error = err / total;
  }
  return q;
}

int MotionQuantiser::inputs() const {
  return static_cast<int>((speed_boundaries.size() + 1) * (yaw_rate_boundaries.size() + 1));
}

int MotionQuantiser::quantise(double speed, double yaw_rate) const {
  auto level = [](const std::vector<double>& b, double x) {
    if (std::isnan(x)) return 0;
    return static_cast<int>(std::upper_bound(b.begin(), b.end(), std::abs(x)) - b.begin());
  };
  return level(speed_boundaries, speed) +
         static_cast<int>(speed_boundaries.size() + 1) * level(yaw_rate_boundaries, yaw_rate);
}

OutputAlphabet::OutputAlphabet(std::vector<int> radices) : radices_(std::move(radices)) {
  long size = 1;
  for (std::size_t i = 0; i < radices_.size(); ++i) {
    if (radices_[i] < 1) {
      throw std::invalid_argument("OutputAlphabet: radix " + std::to_string(i) + " is " +
                                  std::to_string(radices_[i]) + ", must be >= 1");
    }
    size *= radices_[i];
    if (size > kMaxSize) {
      throw std::invalid_argument("OutputAlphabet: more than " + std::to_string(kMaxSize) +
                                  " output symbols; reduce the levels per feature");
    }
  }
  size_ = static_cast<int>(size);
}

int OutputAlphabet::combine(const std::vector<int>& levels) const {
  if (levels.size() != radices_.size()) {
    throw std::invalid_argument("OutputAlphabet::combine: expected " +
                                std::to_string(radices_.size()) + " levels, got " +
                                std::to_string(levels.size()));
  }
  int w = 0, scale = 1;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    if (levels[i] == -1) return -1;
    if (levels[i] < 0 || levels[i] >= radices_[i]) {
      throw std::invalid_argument("OutputAlphabet::combine: level " + std::to_string(levels[i]) +
                                  " of feature " + std::to_string(i) + " out of range");
    }
    w += scale * levels[i];
    scale *= radices_[i];
  }
  return w;
}

std::vector<int> OutputAlphabet::split(int w) const {
  if (w < 0 || w >= size_) {
    throw std::invalid_argument("OutputAlphabet::split: symbol " + std::to_string(w) +
                                " out of range");
  }
  std::vector<int> out;
  for (int r : radices_) {
    out.push_back(w % r);
    w /= r;
  }
  return out;
}

}  // namespace orchard_semantic
