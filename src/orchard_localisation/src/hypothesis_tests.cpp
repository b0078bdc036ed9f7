#include "orchard_localisation/hypothesis_tests.hpp"

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/tools/toms748_solve.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace orchard_localisation {
namespace {

constexpr double kOvershoot = 1.166;  // 2 x 0.583, Siegmund's correction for Gaussian CUSUM

[[noreturn]] void fail(const std::string& what, const std::string& field, double value) {
  std::ostringstream os;
  os << what << ": " << field << " = " << value;
  throw std::invalid_argument(os.str());
}

void requirePositive(const char* what, const char* field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) fail(what, field, value);
}

// log(exp(x) - x - 1) for x > 0, without overflow for large x.
double logExpMinusLinear(double x) {
  if (x > 30.0) return x + std::log1p(-(x + 1.0) * std::exp(-x));
  return std::log(std::expm1(x) - x);
}

// Solves f(h) = 0 for an increasing f on [lo, hi], growing hi until f(hi) > 0.
template <class F>
double solveIncreasing(F f, double lo, const char* what) {
  double flo = f(lo);
  if (flo > 0.0) fail(what, "target ARL0 below the ARL0 at h = 0, f(0)", flo);
  double hi = lo + 1.0;
  double fhi = f(hi);
  for (int i = 0; fhi <= 0.0; ++i) {
    if (i > 60) fail(what, "no bracket found up to h", hi);
    lo = hi;
    flo = fhi;
    hi *= 2.0;
    fhi = f(hi);
  }
  std::uintmax_t iterations = 100;
  boost::math::tools::eps_tolerance<double> tol(40);
  const auto r = boost::math::tools::toms748_solve(f, lo, hi, flo, fhi, tol, iterations);
  return 0.5 * (r.first + r.second);
}

// H0/H1 state machine with hysteresis shared by the tests. Returns true on alarm onset.
void applyHysteresis(TestDecision& d, int& below, const Hysteresis& hyst, bool above,
                     bool below_lower) {
  d.alarm_onset = false;
  d.reinclusion = false;
  if (d.decision == Hypothesis::kH0) {
    if (above) {
      d.decision = Hypothesis::kH1;
      d.alarm_onset = true;
      below = 0;
    }
    return;
  }
  below = below_lower ? below + 1 : 0;
  if (below >= hyst.hold_samples) {
    d.decision = Hypothesis::kH0;
    d.reinclusion = true;
    below = 0;
  }
}

void checkHysteresis(const char* what, const Hysteresis& h, double threshold) {
  if (!(std::isfinite(h.lower_threshold) && h.lower_threshold >= 0.0 &&
        h.lower_threshold <= threshold))
    fail(what, "hysteresis.lower_threshold (must be in [0, threshold])", h.lower_threshold);
  if (h.hold_samples < 1) fail(what, "hysteresis.hold_samples", h.hold_samples);
}

}  // namespace

double normaliseResidual(double r, double sigma) {
  requirePositive("normaliseResidual", "sigma", sigma);
  return r / sigma;
}

WhitenedResidual whitenResidual(const Eigen::VectorXd& r, const Eigen::MatrixXd& S) {
  if (r.size() == 0) fail("whitenResidual", "residual size", 0);
  if (S.rows() != r.size() || S.cols() != r.size())
    fail("whitenResidual", "covariance rows (residual size " + std::to_string(r.size()) + ")",
         static_cast<double>(S.rows()));
  if (!S.allFinite()) fail("whitenResidual", "covariance (not finite), S(0,0)", S(0, 0));
  const double asym = (S - S.transpose()).cwiseAbs().maxCoeff();
  if (asym > 1e-9 * std::max(1.0, S.cwiseAbs().maxCoeff()))
    fail("whitenResidual", "covariance asymmetry max |S - S^T|", asym);
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success)
    fail("whitenResidual", "covariance (not positive definite), S(0,0)", S(0, 0));
  WhitenedResidual w;
  w.z = llt.matrixL().solve(r);
  w.nis = w.z.squaredNorm();
  return w;
}

double arlFromTime(double sample_rate_hz, double mean_time_between_false_alarms_s) {
  requirePositive("arlFromTime", "sample_rate_hz", sample_rate_hz);
  requirePositive("arlFromTime", "mean_time_between_false_alarms_s",
                  mean_time_between_false_alarms_s);
  return sample_rate_hz * mean_time_between_false_alarms_s;
}

double cusumArl(double h, double mu1, double mu) {
  requirePositive("cusumArl", "|mu1|", std::abs(mu1));
  if (!(std::isfinite(h) && h >= 0.0)) fail("cusumArl", "h", h);
  const double m = std::abs(mu1);
  const double b = h / m + kOvershoot;
  const double d = std::copysign(1.0, mu1) * mu - 0.5 * m;  // drift of z - mu1/2 on the side
  if (std::abs(d) < 1e-9) return b * b;
  return (std::exp(-2.0 * d * b) + 2.0 * d * b - 1.0) / (2.0 * d * d);
}

double cusumThreshold(double mu1, double target_arl0, bool two_sided) {
  requirePositive("cusumThreshold", "|mu1|", std::abs(mu1));
  requirePositive("cusumThreshold", "target_arl0", target_arl0);
  const double m = std::abs(mu1);
  const double target_side = two_sided ? 2.0 * target_arl0 : target_arl0;
  // Under H0, D = -mu1/2: ARL0 = (exp(mu1 b) - mu1 b - 1) / (mu1^2 / 2), b = h/mu1 + 1.166.
  const auto f = [&](double h) {
    const double x = m * (h / m + kOvershoot);
    return logExpMinusLinear(x) - std::log(0.5 * m * m * target_side);
  };
  return solveIncreasing(f, 0.0, "cusumThreshold");
}

double glrThreshold(int window, double target_arl0) {
  if (window < 1) fail("glrThreshold", "window", window);
  requirePositive("glrThreshold", "target_arl0", target_arl0);
  const double p = 1.0 / (target_arl0 * window);
  if (!(p < 1.0)) fail("glrThreshold", "target_arl0 x window (must exceed 1)", 1.0 / p);
  const boost::math::chi_squared chi2(1.0);
  return 0.5 * boost::math::quantile(boost::math::complement(chi2, p));
}

double chiSquareThreshold(int dof, double target_arl0) {
  if (dof < 1) fail("chiSquareThreshold", "dof", dof);
  requirePositive("chiSquareThreshold", "target_arl0", target_arl0);
  if (!(target_arl0 > 1.0)) fail("chiSquareThreshold", "target_arl0 (must exceed 1)", target_arl0);
  const boost::math::chi_squared chi2(dof);
  return boost::math::quantile(boost::math::complement(chi2, 1.0 / target_arl0));
}

double chiSquareCusumThreshold(int dof, double lambda, double target_arl0) {
  if (dof < 1) fail("chiSquareCusumThreshold", "dof", dof);
  if (!(std::isfinite(lambda) && lambda > 1.0)) fail("chiSquareCusumThreshold", "lambda", lambda);
  requirePositive("chiSquareCusumThreshold", "target_arl0", target_arl0);
  const double k = 0.5 * dof * (std::log(lambda) - 1.0 + 1.0 / lambda);
  const auto f = [&](double h) {
    if (h <= 0.0) return -std::numeric_limits<double>::infinity();
    return logExpMinusLinear(h) - std::log(k * target_arl0);
  };
  // f(0) = -inf: start the bracket just above zero.
  return solveIncreasing(f, 1e-9, "chiSquareCusumThreshold");
}

// ---------------------------------------------------------------------------------------------

CusumTest::CusumTest(const CusumParams& params) : p_(params) {
  requirePositive("CusumTest", "|mu1|", std::abs(p_.mu1));
  requirePositive("CusumTest", "threshold", p_.threshold);
  checkHysteresis("CusumTest", p_.hysteresis, p_.threshold);
  if (!(p_.statistic_cap == 0.0 || p_.statistic_cap >= p_.threshold))
    fail("CusumTest", "statistic_cap (0 or >= threshold)", p_.statistic_cap);
  p_.mu1 = std::abs(p_.mu1);
  last_.threshold = p_.threshold;
}

void CusumTest::step(Side& side, double sign, double z) {
  if (side.g <= 0.0) {
    side.start = n_;
    side.sum = 0.0;
  }
  side.g = std::max(0.0, side.g + p_.mu1 * (sign * z - 0.5 * p_.mu1));
  if (p_.statistic_cap > 0.0) side.g = std::min(side.g, p_.statistic_cap);
  side.sum += z;
}

TestDecision CusumTest::update(double z) {
  step(pos_, 1.0, z);
  if (p_.two_sided) step(neg_, -1.0, z);
  const Side& top = (p_.two_sided && neg_.g > pos_.g) ? neg_ : pos_;
  last_.statistic = top.g;
  applyHysteresis(last_, below_, p_.hysteresis, top.g > p_.threshold,
                  top.g < p_.hysteresis.lower_threshold);
  if (last_.alarm_onset) {
    last_.change_time = top.start;
    last_.magnitude = top.sum / static_cast<double>(n_ - top.start + 1);
  }
  ++n_;
  return last_;
}

void CusumTest::reset() {
  pos_ = Side{};
  neg_ = Side{};
  below_ = 0;
  last_.decision = Hypothesis::kH0;
  last_.statistic = 0.0;
  last_.alarm_onset = last_.reinclusion = false;
}

GlrTest::GlrTest(const GlrParams& params) : p_(params) {
  if (p_.window < 1) fail("GlrTest", "window", p_.window);
  requirePositive("GlrTest", "threshold", p_.threshold);
  checkHysteresis("GlrTest", p_.hysteresis, p_.threshold);
  last_.threshold = p_.threshold;
}

TestDecision GlrTest::update(double z) {
  window_.push_back(z);
  if (static_cast<int>(window_.size()) > p_.window) window_.pop_front();
  double sum = 0.0, best = 0.0, best_mean = 0.0;
  std::int64_t best_len = 1;
  std::int64_t len = 0;
  for (auto it = window_.rbegin(); it != window_.rend(); ++it) {
    sum += *it;
    ++len;
    const double g = sum * sum / (2.0 * static_cast<double>(len));
    if (g > best) {
      best = g;
      best_len = len;
      best_mean = sum / static_cast<double>(len);
    }
  }
  last_.statistic = best;
  applyHysteresis(last_, below_, p_.hysteresis, best > p_.threshold,
                  best < p_.hysteresis.lower_threshold);
  if (last_.alarm_onset) {
    last_.change_time = n_ - best_len + 1;
    last_.magnitude = best_mean;
  }
  ++n_;
  return last_;
}

void GlrTest::reset() {
  window_.clear();
  below_ = 0;
  last_.decision = Hypothesis::kH0;
  last_.statistic = 0.0;
  last_.alarm_onset = last_.reinclusion = false;
}

ChiSquareTest::ChiSquareTest(const ChiSquareParams& params) : p_(params) {
  if (p_.dof < 1) fail("ChiSquareTest", "dof", p_.dof);
  if (!(std::isfinite(p_.lambda) && p_.lambda > 1.0)) fail("ChiSquareTest", "lambda", p_.lambda);
  requirePositive("ChiSquareTest", "threshold", p_.threshold);
  if (!(std::isfinite(p_.single_threshold) && p_.single_threshold >= 0.0))
    fail("ChiSquareTest", "single_threshold", p_.single_threshold);
  checkHysteresis("ChiSquareTest", p_.hysteresis, p_.threshold);
  if (!(p_.statistic_cap == 0.0 || p_.statistic_cap >= p_.threshold))
    fail("ChiSquareTest", "statistic_cap (0 or >= threshold)", p_.statistic_cap);
  last_.threshold = p_.threshold;
}

TestDecision ChiSquareTest::update(double nis) {
  if (!(std::isfinite(nis) && nis >= 0.0)) fail("ChiSquareTest::update", "nis", nis);
  if (g_ <= 0.0) {
    start_ = n_;
    sum_ = 0.0;
  }
  const double s = -0.5 * p_.dof * std::log(p_.lambda) + 0.5 * nis * (1.0 - 1.0 / p_.lambda);
  g_ = std::max(0.0, g_ + s);
  if (p_.statistic_cap > 0.0) g_ = std::min(g_, p_.statistic_cap);
  sum_ += nis;
  const bool gate = p_.single_threshold > 0.0;
  const bool single_alarm = gate && nis > p_.single_threshold;
  last_.statistic = g_;
  applyHysteresis(last_, below_, p_.hysteresis, g_ > p_.threshold || single_alarm,
                  g_ < p_.hysteresis.lower_threshold && !single_alarm);
  if (last_.alarm_onset) {
    if (g_ > p_.threshold) {
      last_.change_time = start_;
      last_.magnitude = sum_ / static_cast<double>((n_ - start_ + 1) * p_.dof);
    } else {
      last_.change_time = n_;
      last_.magnitude = nis / p_.dof;
    }
  }
  ++n_;
  return last_;
}

void ChiSquareTest::reset() {
  g_ = 0.0;
  sum_ = 0.0;
  below_ = 0;
  last_.decision = Hypothesis::kH0;
  last_.statistic = 0.0;
  last_.alarm_onset = last_.reinclusion = false;
}

}  // namespace orchard_localisation
