// Hypothesis tests on normalised residuals: false-alarm rates against the thresholds derived
// from a target ARL0, detection delays against Siegmund's approximation, change-time
// estimates, re-inclusion, and the chi-square (NIS) test. Fixed seeds; the Monte Carlo
// tolerances are derived from the run-length statistics in each test.
#include "orchard_localisation/hypothesis_tests.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <random>
#include <stdexcept>
#include <vector>

namespace ol = orchard_localisation;

namespace {

struct RunStats {
  double mean = 0.0;
  double sd = 0.0;
  std::size_t n = 0;
  double se() const { return sd / std::sqrt(static_cast<double>(n)); }
};

RunStats stats(const std::vector<double>& v) {
  RunStats s;
  s.n = v.size();
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(s.sd / static_cast<double>(v.size() > 1 ? v.size() - 1 : 1));
  return s;
}

// Run lengths (samples from restart to alarm, alarm sample included) of a test fed with
// `samples` draws of `draw`, restarting the test after every alarm.
template <class Test, class Draw>
std::vector<double> runLengths(Test& test, Draw draw, std::size_t samples) {
  std::vector<double> lengths;
  double run = 0.0;
  for (std::size_t i = 0; i < samples; ++i) {
    ++run;
    if (test.update(draw()).alarm_onset) {
      lengths.push_back(run);
      run = 0.0;
      test.reset();
    }
  }
  return lengths;
}

}  // namespace

TEST(Normalisation, ScalarAndErrors) {
  EXPECT_DOUBLE_EQ(ol::normaliseResidual(0.3, 0.15), 2.0);
  EXPECT_THROW(ol::normaliseResidual(1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(ol::normaliseResidual(1.0, -1.0), std::invalid_argument);
  EXPECT_THROW(ol::normaliseResidual(1.0, std::nan("")), std::invalid_argument);
}

TEST(Normalisation, WhitenedVectorIsStandardNormal) {
  Eigen::Matrix2d S;
  S << 4.0, 1.2, 1.2, 1.0;
  const Eigen::Vector2d r(1.0, -0.5);
  const auto w = ol::whitenResidual(r, S);
  // NIS equals r^T S^-1 r (exact algebra, rounding only).
  EXPECT_NEAR(w.nis, r.dot(S.inverse() * r), 1e-12);
  EXPECT_NEAR(w.z.squaredNorm(), w.nis, 1e-12);

  // Whitened samples of N(0, S) have identity covariance: each entry of the sample covariance
  // of n draws has standard error <= sqrt(2/n); 4 standard errors.
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01;
  const Eigen::Matrix2d L = S.llt().matrixL();
  const int n = 20000;
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d x = L * Eigen::Vector2d(n01(rng), n01(rng));
    const Eigen::VectorXd z = ol::whitenResidual(x, S).z;
    C += z * z.transpose();
  }
  C /= n;
  EXPECT_LT((C - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff(), 4.0 * std::sqrt(2.0 / n));

  Eigen::Matrix2d not_pd;
  not_pd << 1.0, 2.0, 2.0, 1.0;
  EXPECT_THROW(ol::whitenResidual(r, not_pd), std::invalid_argument);
  Eigen::Matrix2d asym;
  asym << 1.0, 0.5, 0.0, 1.0;
  EXPECT_THROW(ol::whitenResidual(r, asym), std::invalid_argument);
  EXPECT_THROW(ol::whitenResidual(Eigen::Vector3d(1, 2, 3), S), std::invalid_argument);
}

TEST(Thresholds, FromFalseAlarmRate) {
  // One false alarm per 10 h at 10 Hz.
  const double arl0 = ol::arlFromTime(10.0, 10.0 * 3600.0);
  EXPECT_DOUBLE_EQ(arl0, 360000.0);
  for (double mu1 : {1.0, 2.0, 4.0}) {
    const double h2 = ol::cusumThreshold(mu1, arl0, true);
    const double h1 = ol::cusumThreshold(mu1, arl0, false);
    // The solver's root reproduces the target through the approximation (tolerance of the
    // root finder, 40 bits).
    EXPECT_NEAR(ol::cusumArl(h2, mu1, 0.0) / (2.0 * arl0), 1.0, 1e-6) << mu1;
    EXPECT_NEAR(ol::cusumArl(h1, mu1, 0.0) / arl0, 1.0, 1e-6) << mu1;
    // Two-sided needs a higher threshold, by ln 2 for large h (ARL0 ~ exp(h)).
    EXPECT_NEAR(h2 - h1, std::log(2.0), 0.01) << mu1;
    std::cout << "[ figures  ] CUSUM mu1=" << mu1 << " h(10 h at 10 Hz, two-sided)=" << h2
              << " delay at mu1=" << ol::cusumArl(h2, mu1, mu1) << " samples\n";
  }
  const double hg = ol::glrThreshold(50, arl0);
  // P(chi2_1 > 2h) = erfc(sqrt(h)) must equal 1 / (ARL0 M) (independent of Boost.Math).
  EXPECT_NEAR(std::erfc(std::sqrt(hg)) * 50.0 * arl0, 1.0, 1e-6);
  EXPECT_NEAR(ol::chiSquareThreshold(2, 100.0), -2.0 * std::log(0.01), 1e-9);  // chi2(2) tail
  const double hc = ol::chiSquareCusumThreshold(2, 4.0, arl0);
  const double k = std::log(4.0) - 1.0 + 0.25;
  EXPECT_NEAR((std::exp(hc) - hc - 1.0) / k / arl0, 1.0, 1e-6);
  std::cout << "[ figures  ] GLR M=50 h=" << hg << ", NIS CUSUM dof=2 lambda=4 h=" << hc << "\n";

  EXPECT_THROW(ol::cusumThreshold(0.0, arl0, true), std::invalid_argument);
  EXPECT_THROW(ol::cusumThreshold(1.0, -1.0, true), std::invalid_argument);
  EXPECT_THROW(ol::cusumThreshold(4.0, 1.0, true), std::invalid_argument);  // below ARL0(0)
  EXPECT_THROW(ol::arlFromTime(0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(ol::glrThreshold(0, arl0), std::invalid_argument);
  EXPECT_THROW(ol::chiSquareCusumThreshold(2, 1.0, arl0), std::invalid_argument);
  EXPECT_THROW(ol::CusumTest(ol::CusumParams{1.0, -1.0, true, 0.0, {0.5, 10}}),
               std::invalid_argument);
  EXPECT_THROW(ol::CusumTest(ol::CusumParams{1.0, 5.0, true, 0.0, {6.0, 10}}),
               std::invalid_argument);
  EXPECT_THROW(ol::GlrTest(ol::GlrParams{0, 5.0, {1.0, 10}}), std::invalid_argument);
}

// Mean run length on white N(0,1) agrees with the target ARL0 (set short, 500 samples, so
// that 1e6 samples give ~2000 alarms). Run lengths are roughly exponential: relative standard
// error of the mean ~ 1/sqrt(n) ~ 2.2 %. Tolerance: 3 standard errors plus the accuracy of
// Siegmund's approximation (a few per cent at these h, Basseville & Nikiforov table 5.1),
// taken as 5 %.
TEST(Cusum, FalseAlarmRateMatchesTarget) {
  for (double mu1 : {1.0, 2.0}) {
    const double target = 500.0;
    ol::CusumParams p;
    p.mu1 = mu1;
    p.threshold = ol::cusumThreshold(mu1, target, true);
    p.hysteresis = {0.0, 1};
    ol::CusumTest test(p);
    std::mt19937_64 rng(42);
    std::normal_distribution<double> n01;
    const auto rl = runLengths(
        test, [&] { return n01(rng); }, 1000000);
    const auto s = stats(rl);
    std::cout << "[ figures  ] CUSUM mu1=" << mu1 << " h=" << p.threshold
              << " target ARL0=" << target << " measured=" << s.mean << " +- " << s.se()
              << " (n=" << s.n << ", sd/mean=" << s.sd / s.mean << ")\n";
    ASSERT_GT(s.n, 1000u);
    EXPECT_NEAR(s.mean, target, 3.0 * s.se() + 0.05 * target) << mu1;
    // Roughly exponential run lengths (sd/mean = 1 for an exponential; 10 % for the
    // discreteness and the non-exponential start).
    EXPECT_NEAR(s.sd / s.mean, 1.0, 0.1);
  }
}

// Detection delay for a step of mu1 = 2 sigma and 4 sigma at the threshold of one false alarm
// per 10 h at 10 Hz, against Siegmund's ARL1 = (exp(-mu1 b) + mu1 b - 1)/(mu1^2/2),
// b = h/mu1 + 1.166 (~ (h + 1.166 mu1 - 1)/(mu1^2/2)). 2000 trials: 3 standard errors of the
// mean delay plus half a sample for the discrete alarm time.
TEST(Cusum, DetectionDelayMatchesSiegmund) {
  const double arl0 = ol::arlFromTime(10.0, 36000.0);
  for (double mu : {2.0, 4.0}) {
    ol::CusumParams p;
    p.mu1 = mu;
    p.threshold = ol::cusumThreshold(mu, arl0, true);
    ol::CusumTest test(p);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n01;
    std::vector<double> delays;
    for (int trial = 0; trial < 2000; ++trial) {
      test.reset();
      for (int k = 1; k < 1000; ++k) {
        if (test.update(mu + n01(rng)).alarm_onset) {
          delays.push_back(k);
          break;
        }
      }
    }
    const auto s = stats(delays);
    const double theory = ol::cusumArl(p.threshold, mu, mu);
    std::cout << "[ figures  ] CUSUM step " << mu << " sigma: h=" << p.threshold
              << " delay measured=" << s.mean << " +- " << s.se() << " Siegmund=" << theory
              << " (h+1.166mu1-1)/(mu1^2/2)=" << (p.threshold + 1.166 * mu - 1.0) / (mu * mu / 2)
              << "\n";
    ASSERT_EQ(delays.size(), 2000u);
    EXPECT_NEAR(s.mean, theory, 3.0 * s.se() + 0.5) << mu;
    // The opposite sign is detected equally fast by the two-sided test.
    test.reset();
    int k = 1;
    while (!test.update(-mu + n01(rng)).alarm_onset && k < 1000) ++k;
    EXPECT_LT(k, 4.0 * theory);
    EXPECT_LT(test.last().magnitude, 0.0);
  }
}

// After 300 samples of H0 a step of 2 sigma: the change time estimate (last zero of g) is
// within a few samples and the magnitude within the noise of the mean over the detection
// delay (sigma/sqrt(delay) ~ 0.3; biased upwards because the CUSUM stops on a high excursion).
TEST(Cusum, ChangeTimeAndMagnitude) {
  ol::CusumParams p;
  p.mu1 = 2.0;
  p.threshold = ol::cusumThreshold(2.0, 360000.0, true);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01;
  std::vector<double> err, mag;
  for (int trial = 0; trial < 500; ++trial) {
    ol::CusumTest test(p);
    const int k0 = 300;
    for (int k = 0; k < 1000; ++k) {
      const auto d = test.update((k >= k0 ? 2.0 : 0.0) + n01(rng));
      if (d.alarm_onset) {
        err.push_back(static_cast<double>(d.change_time - k0));
        mag.push_back(d.magnitude);
        break;
      }
    }
  }
  ASSERT_EQ(err.size(), 500u);  // no false alarm in 300 samples at ARL0 = 360000
  std::vector<double> abs_err;
  for (double e : err) abs_err.push_back(std::abs(e));
  std::sort(abs_err.begin(), abs_err.end());
  const auto m = stats(mag);
  std::cout << "[ figures  ] CUSUM change time |error| median=" << abs_err[250]
            << " 90%=" << abs_err[450] << " samples; magnitude=" << m.mean << " sd " << m.sd
            << "\n";
  EXPECT_LE(abs_err[250], 1.0);
  EXPECT_LE(abs_err[450], 3.0);
  EXPECT_NEAR(m.mean, 2.0, 0.5);
}

// Re-inclusion: a 4 sigma fault from sample 200 to 500. H1 during the fault only; H0 again
// after the fault once g (capped at 2h) has decayed below the lower threshold at the drift
// mu1^2/2 per sample and stayed there for the hold time.
TEST(Cusum, ReinclusionAfterFaultEnds) {
  ol::CusumParams p;
  p.mu1 = 4.0;
  p.threshold = ol::cusumThreshold(4.0, 360000.0, true);
  p.statistic_cap = 2.0 * p.threshold;
  // Lower threshold h/2: under H0 an increment 4 (z - 2) > h/2 ~ 5.5 needs z > 3.4 (3e-4
  // per sample and side), so the hold time is not restarted by noise.
  p.hysteresis = {0.5 * p.threshold, 20};
  ol::CusumTest test(p);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01;
  int onset = -1, back = -1;
  for (int k = 0; k < 1500; ++k) {
    const auto d = test.update((k >= 200 && k < 500 ? 4.0 : 0.0) + n01(rng));
    if (d.alarm_onset) {
      EXPECT_EQ(onset, -1) << "second alarm at " << k;
      onset = k;
    }
    if (d.reinclusion) {
      EXPECT_EQ(back, -1) << "second re-inclusion at " << k;
      back = k;
    }
    if (k > 210 && k < 500) EXPECT_EQ(d.decision, ol::Hypothesis::kH1) << k;
  }
  // Decay time from the cap: (2h - h/2)/(mu1^2/2) samples, + hold, + 4 samples for the
  // noise (increments 4 (z - 2) have sd 4 = half the mean drift: 3 sd over ~3 samples is
  // covered by ~3 more samples of drift, +1 for the sample index).
  const double decay = (p.statistic_cap - p.hysteresis.lower_threshold) / 8.0;
  std::cout << "[ figures  ] CUSUM re-inclusion: onset " << onset << ", H0 again at " << back
            << " (fault end 500, expected <= " << 500 + decay + 20 + 4 << ")\n";
  EXPECT_GE(onset, 200);
  EXPECT_LE(onset, 205);
  EXPECT_GE(back, 500 + 20);
  EXPECT_LE(back, 500 + decay + 20 + 4);
  EXPECT_EQ(test.last().decision, ol::Hypothesis::kH0);
}

// GLR false-alarm rate: the Bonferroni threshold bounds the per-sample alarm probability by
// 1/target, so the measured ARL0 is at least the target (minus 3 standard errors of the
// mean). The alarm probability is also at least that of the single lag n-k+1 = 1, which is
// 1/(target M): ARL0 <= M x target. The correlation of the statistic over the window and
// over time makes the Bonferroni threshold conservative; the measured factor is reported.
TEST(Glr, FalseAlarmRateBoundedByBonferroni) {
  const double target = 500.0;
  ol::GlrParams p;
  p.window = 50;
  p.threshold = ol::glrThreshold(p.window, target);
  p.hysteresis = {0.0, 1};
  ol::GlrTest test(p);
  std::mt19937_64 rng(43);
  std::normal_distribution<double> n01;
  const auto rl = runLengths(
      test, [&] { return n01(rng); }, 1000000);
  const auto s = stats(rl);
  std::cout << "[ figures  ] GLR M=50 h=" << p.threshold << " target ARL0=" << target
            << " measured=" << s.mean << " +- " << s.se() << " (n=" << s.n << ")\n";
  ASSERT_GT(s.n, 20u);
  EXPECT_GT(s.mean, target - 3.0 * s.se());
  EXPECT_LT(s.mean, p.window * target);
}

// GLR change-time estimate (argmax over the window) for a 2 sigma step at sample 300, and the
// magnitude (mean since the estimated change) within sigma/sqrt(delay) noise.
TEST(Glr, ChangeTimeAndMagnitude) {
  ol::GlrParams p;
  p.window = 50;
  p.threshold = ol::glrThreshold(50, 360000.0);
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n01;
  std::vector<double> abs_err, mag, delay;
  for (int trial = 0; trial < 500; ++trial) {
    ol::GlrTest test(p);
    const int k0 = 300;
    for (int k = 0; k < 1000; ++k) {
      const auto d = test.update((k >= k0 ? 2.0 : 0.0) + n01(rng));
      if (d.alarm_onset) {
        abs_err.push_back(std::abs(static_cast<double>(d.change_time - k0)));
        mag.push_back(d.magnitude);
        delay.push_back(k - k0 + 1);
        break;
      }
    }
  }
  ASSERT_EQ(abs_err.size(), 500u);
  std::sort(abs_err.begin(), abs_err.end());
  const auto m = stats(mag);
  const auto dl = stats(delay);
  std::cout << "[ figures  ] GLR 2 sigma step: delay=" << dl.mean
            << " change time |error| median=" << abs_err[250] << " 90%=" << abs_err[450]
            << "; magnitude=" << m.mean << " sd " << m.sd << "\n";
  EXPECT_LE(abs_err[250], 1.0);
  EXPECT_LE(abs_err[450], 3.0);
  EXPECT_NEAR(m.mean, 2.0, 0.5);
  // Delay: the statistic grows as n mu^2/2 = 2 n, so about h/2 samples plus noise.
  EXPECT_NEAR(dl.mean, p.threshold / 2.0, 0.5 * p.threshold / 2.0);
}

TEST(Glr, ReinclusionAfterFaultEnds) {
  ol::GlrParams p;
  p.window = 50;
  p.threshold = ol::glrThreshold(50, 360000.0);
  // Lower threshold h/2 ~ 7.4: under H0 the windowed maximum of M = 50 correlated
  // chi2(1)/2 lags exceeds it with probability < M P(chi2_1 > 14.8) ~ 6e-3 per sample.
  p.hysteresis = {0.5 * p.threshold, 20};
  ol::GlrTest test(p);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n01;
  int onset = -1, back = -1;
  for (int k = 0; k < 1000; ++k) {
    const auto d = test.update((k >= 200 && k < 400 ? -3.0 : 0.0) + n01(rng));
    if (d.alarm_onset && onset < 0) onset = k;
    if (d.reinclusion && back < 0) back = k;
  }
  std::cout << "[ figures  ] GLR re-inclusion: onset " << onset << ", H0 again at " << back
            << " (fault 200..400, window 50, hold 20)\n";
  EXPECT_GE(onset, 200);
  EXPECT_LE(onset, 210);
  EXPECT_LT(test.last().magnitude, 0.0);
  // The fault has left the window M samples after its end (earlier, once the lags that
  // contain it no longer exceed h/2), then the hold time; +30 samples for the noise.
  EXPECT_GE(back, 400 + 20);
  EXPECT_LE(back, 400 + 50 + 20 + 30);
  EXPECT_EQ(test.last().decision, ol::Hypothesis::kH0);
}

// Chi-square test on 2-D Gaussian innovations whitened with their covariance: per-sample
// gate false-alarm frequency (binomial, 4 standard errors); the NIS CUSUM ARL0: Wald's
// approximation neglects the overshoot, so measured >= target - 3 SE; and an alarm happens
// at least whenever one increment exceeds h, q > (h + ln lambda)/((1 - 1/lambda)/2) =
// q1, P = exp(-q1/2) for chi2(2): ARL0 <= exp(q1/2). Detection of a covariance inflation
// lambda = 4: for dof = 2 the positive part of s is exponential (q is), so the overshoot over
// h is exponential with mean (1 - 1/lambda)/2 x E1[q] = lambda - 1 (memoryless), and Wald's
// identity gives the delay (h + lambda - 1) / K1, K1 = E1[s] = dof/2 (lambda - 1 - ln lambda)
// (reflections at zero, rare under H1, raise g and shorten it slightly): 3 SE + 0.5 sample.
TEST(ChiSquare, NisGateCusumAndDetection) {
  Eigen::Matrix2d S;
  S << 0.25, 0.1, 0.1, 0.16;
  const Eigen::Matrix2d L = S.llt().matrixL();
  std::mt19937_64 rng(12);
  std::normal_distribution<double> n01;
  auto nis = [&](double scale) {
    const Eigen::Vector2d r = std::sqrt(scale) * (L * Eigen::Vector2d(n01(rng), n01(rng)));
    return ol::whitenResidual(r, S).nis;
  };

  const double gate = ol::chiSquareThreshold(2, 100.0);
  const int n_gate = 100000;
  int above = 0;
  for (int i = 0; i < n_gate; ++i) above += nis(1.0) > gate;
  const double pa = static_cast<double>(above) / n_gate;
  EXPECT_NEAR(pa, 0.01, 4.0 * std::sqrt(0.01 * 0.99 / n_gate));

  const double target = 500.0;
  ol::ChiSquareParams p;
  p.dof = 2;
  p.lambda = 4.0;
  p.threshold = ol::chiSquareCusumThreshold(2, 4.0, target);
  p.hysteresis = {0.0, 1};
  ol::ChiSquareTest test(p);
  const auto rl = runLengths(
      test, [&] { return nis(1.0); }, 400000);
  const auto s = stats(rl);
  std::cout << "[ figures  ] NIS gate 1%: measured " << pa << "; NIS CUSUM h=" << p.threshold
            << " target ARL0=" << target << " measured=" << s.mean << " +- " << s.se()
            << " (n=" << s.n << ")\n";
  ASSERT_GT(s.n, 50u);
  EXPECT_GT(s.mean, target - 3.0 * s.se());
  const double q1 = (p.threshold + std::log(4.0)) / (0.5 * (1.0 - 0.25));
  EXPECT_LT(s.mean, std::exp(q1 / 2.0));

  ol::ChiSquareParams q = p;
  q.threshold = ol::chiSquareCusumThreshold(2, 4.0, 360000.0);
  ol::ChiSquareTest det(q);
  std::vector<double> delays, lam;
  for (int trial = 0; trial < 1000; ++trial) {
    det.reset();
    for (int k = 1; k < 500; ++k) {
      const auto d = det.update(nis(4.0));
      if (d.alarm_onset) {
        delays.push_back(k);
        lam.push_back(d.magnitude);
        break;
      }
    }
  }
  ASSERT_EQ(delays.size(), 1000u);
  const auto ds = stats(delays);
  const double k1 = 0.5 * 2 * (4.0 - 1.0 - std::log(4.0));
  const double wald = (q.threshold + 4.0 - 1.0) / k1;
  std::cout << "[ figures  ] NIS CUSUM lambda=4: h=" << q.threshold << " delay measured=" << ds.mean
            << " +- " << ds.se() << " Wald (h+lambda-1)/K1=" << wald
            << " lambda_hat=" << stats(lam).mean << "\n";
  EXPECT_NEAR(ds.mean, wald, 3.0 * ds.se() + 0.5);
  EXPECT_GT(stats(lam).mean, 2.0);  // inflation clearly estimated above 1
  EXPECT_THROW(det.update(-1.0), std::invalid_argument);
}
