// Residual normalisation and change-detection tests (SPEC.md section 3): the events H1
// (faulty) / H0 (normal) of the localisation supervisor come from these tests applied to the
// residuals of the structural analysis. ROS-free; time is the sample index given by the caller.
//
// Conventions: every test consumes a normalised residual stream that is white N(0,1) (scalar)
// or chi-square distributed (NIS) under H0. Thresholds are derived from a target mean time
// between false alarms, expressed as an average run length ARL0 in samples
// (arlFromTime(rate, time)).
#pragma once

#include <Eigen/Dense>

#include <cstdint>
#include <deque>

namespace orchard_localisation {

// ---------------------------------------------------------------------------------------------
// Normalisation

// z = r / sigma. Throws std::invalid_argument if sigma is not finite and positive.
double normaliseResidual(double r, double sigma);

struct WhitenedResidual {
  Eigen::VectorXd z;  // L^-1 r with S = L L^T (Cholesky, Eigen::LLT): N(0, I) under H0
  double nis = 0.0;   // r^T S^-1 r = |z|^2 (squared Mahalanobis distance), chi2(dim) under H0
};

// Whitens a vector residual r with covariance S. Throws std::invalid_argument on a size
// mismatch, an empty residual or an S that is not symmetric positive definite.
WhitenedResidual whitenResidual(const Eigen::VectorXd& r, const Eigen::MatrixXd& S);

// ---------------------------------------------------------------------------------------------
// Thresholds from a target false-alarm rate

// Target average run length under H0 in samples: sample rate [Hz] x mean time between false
// alarms [s] (e.g. 10 Hz and one false alarm per 10 h -> 360000 samples). Throws on
// non-positive arguments.
double arlFromTime(double sample_rate_hz, double mean_time_between_false_alarms_s);

// Siegmund's approximation of the average run length of the one-sided CUSUM
//   g_n = max(0, g_{n-1} + mu1 (z_n - mu1/2))   (log-likelihood ratio of N(mu1,1) vs N(0,1))
// with alarm when g_n > h, when the true mean of z is mu:
//   ARL(mu) = (exp(-2 D b) + 2 D b - 1) / (2 D^2),  D = mu - mu1/2,  b = h/mu1 + 1.166
// (b^2 at D = 0). Siegmund (1985), as given in Basseville & Nikiforov (1993), section 5.2;
// 1.166 = 2 x 0.583 is the Gaussian overshoot correction (in units of sigma). ARL0 is ARL(0), the
// detection delay is ARL(mu1).
double cusumArl(double h, double mu1, double mu);

// The CUSUM threshold h for a target ARL0 (samples). Two-sided (both signs of the change):
// 1/ARL0 = 1/ARL0+ + 1/ARL0-, so each side is designed for 2 x target. Solved with
// Boost.Math's toms748_solve. Throws std::invalid_argument if the target is not reachable
// (ARL0 at h = 0 already exceeds it) or the arguments are not positive.
double cusumThreshold(double mu1, double target_arl0, bool two_sided);

// GLR threshold for a window of M samples: for a fixed change time k the statistic
// 2 G_k = (sum z)^2 / (n-k+1) is chi2(1) under H0; with a Bonferroni bound over the M change
// times, the per-sample false-alarm probability is <= M P(chi2_1 > 2h) = 1 / target_arl0.
// Conservative (the events are correlated over the lags and over time): the true ARL0 is
// longer, at most M x target (the lag-1 event alone has probability 1/(M target)).
double glrThreshold(int window, double target_arl0);

// Per-sample chi-square threshold: P(chi2_dof > h) = 1 / target_arl0.
double chiSquareThreshold(int dof, double target_arl0);

// CUSUM on the NIS for a change of the innovation covariance S -> lambda S (lambda > 1):
//   s_n = -dof/2 ln(lambda) + q_n/2 (1 - 1/lambda)   (log-likelihood ratio of q_n)
// Threshold from Wald's approximation for log-likelihood-ratio increments,
//   ARL0 = (exp(h) - h - 1) / K,  K = dof/2 (ln lambda - 1 + 1/lambda) = -E0[s],
// which neglects the overshoot and is therefore conservative (true ARL0 longer). Solved with
// toms748_solve. Detection delay for the designed lambda (Wald's identity, no reflection):
// (h + E1[overshoot]) / K1, K1 = dof/2 (lambda - 1 - ln lambda); for dof = 2 the overshoot
// is exponential with mean lambda - 1.
double chiSquareCusumThreshold(int dof, double lambda, double target_arl0);

// ---------------------------------------------------------------------------------------------
// Decisions and hysteresis

enum class Hypothesis { kH0, kH1 };

struct TestDecision {
  Hypothesis decision = Hypothesis::kH0;
  bool alarm_onset = false;       // true on the sample where H0 -> H1
  bool reinclusion = false;       // true on the sample where H1 -> H0
  double statistic = 0.0;         // current test statistic
  double threshold = 0.0;         // alarm threshold h
  std::int64_t change_time = -1;  // estimated change time (sample index), -1 if no alarm yet
  double magnitude = 0.0;         // estimated change magnitude (mean of z, or lambda for NIS)
};

// After an alarm the test declares H0 again only when the statistic has stayed below
// `lower_threshold` for `hold_samples` consecutive samples (re-inclusion of the sensor).
struct Hysteresis {
  double lower_threshold = 0.0;
  int hold_samples = 1;
};

// ---------------------------------------------------------------------------------------------
// Tests

struct CusumParams {
  double mu1 = 1.0;        // designed change magnitude, in sigma (|mu1| > 0)
  double threshold = 5.0;  // h, in log-likelihood-ratio units (cusumThreshold)
  bool two_sided = true;   // detect +mu1 and -mu1
  // Upper bound on g (0 = unbounded). A bounded g returns below the lower threshold within
  // (cap - lower) / (mu1^2/2) samples after the fault ends instead of after about as long as
  // the fault lasted; it does not change ARL0 or the detection delay (cap >= threshold).
  double statistic_cap = 0.0;
  Hysteresis hysteresis{2.5, 10};  // lower threshold e.g. h/2
};

class CusumTest {
 public:
  explicit CusumTest(const CusumParams& params);  // throws std::invalid_argument
  TestDecision update(double z);                  // one normalised residual sample
  void reset();                                   // statistics and state to H0, n kept
  const TestDecision& last() const { return last_; }
  std::int64_t sampleIndex() const { return n_; }  // index of the next sample

 private:
  struct Side {
    double g = 0.0;
    double sum = 0.0;  // sum of z since the statistic was last zero
    std::int64_t start = 0;
  };
  void step(Side& side, double sign, double z);
  CusumParams p_;
  Side pos_, neg_;
  std::int64_t n_ = 0;
  int below_ = 0;
  TestDecision last_;
};

struct GlrParams {
  int window = 50;                 // M, number of candidate change times
  double threshold = 8.0;          // h on max_k (sum_{i=k..n} z_i)^2 / (2 (n-k+1)) (glrThreshold)
  Hysteresis hysteresis{4.0, 10};  // lower threshold e.g. h/2
};

class GlrTest {
 public:
  explicit GlrTest(const GlrParams& params);  // throws std::invalid_argument
  TestDecision update(double z);
  void reset();  // clears the window, state to H0
  const TestDecision& last() const { return last_; }

 private:
  GlrParams p_;
  std::deque<double> window_;
  std::int64_t n_ = 0;
  int below_ = 0;
  TestDecision last_;
};

struct ChiSquareParams {
  int dof = 2;                     // dimension of the vector residual
  double lambda = 4.0;             // designed covariance inflation S -> lambda S (> 1)
  double threshold = 8.0;          // CUSUM h (chiSquareCusumThreshold)
  double single_threshold = 0.0;   // optional per-sample NIS gate (chiSquareThreshold), 0 = off
  double statistic_cap = 0.0;      // upper bound on the CUSUM (0 = unbounded), see CusumParams
  Hysteresis hysteresis{4.0, 10};  // lower threshold e.g. h/2
};

// Chi-square test on the NIS q = r^T S^-1 r with a CUSUM on its log-likelihood ratio.
// Magnitude estimate: lambda_hat = mean(q)/dof since the estimated change time.
class ChiSquareTest {
 public:
  explicit ChiSquareTest(const ChiSquareParams& params);  // throws std::invalid_argument
  TestDecision update(double nis);
  TestDecision update(const WhitenedResidual& w) { return update(w.nis); }
  void reset();
  const TestDecision& last() const { return last_; }

 private:
  ChiSquareParams p_;
  double g_ = 0.0, sum_ = 0.0;
  std::int64_t start_ = 0, n_ = 0;
  int below_ = 0;
  TestDecision last_;
};

}  // namespace orchard_localisation
