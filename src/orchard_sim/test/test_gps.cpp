// GPS model: error statistics per fix quality, hysteresis, HDOP, artifacts on leaving the
// canopy, the scripted gps faults and determinism.
//
// Statistics of a first-order Gauss-Markov error (correlation time tau) over a run of length
// T: the samples are correlated, so tolerances use the effective number of independent
// samples N_eff = T / (2 tau) (conservative); 4-sigma bounds, deterministic seeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "orchard_sim/sensors.hpp"

using orchard_sim::FaultSpec;
using orchard_sim::GpsFixData;
using orchard_sim::GpsModel;
using orchard_sim::GpsParams;
using orchard_sim::Point2;
using orchard_sim::Scenario;
using orchard_sim::TractorState;

namespace {

constexpr double kDt = 0.1;  // 10 Hz fixes

/// Straight drive at 1 m/s along `yaw` from the origin.
TractorState straightTruth(double t, double yaw = 0.3) {
  TractorState s;
  s.t = t;
  s.yaw = yaw;
  s.speed = 1.0;
  s.x = t * std::cos(yaw);
  s.y = t * std::sin(yaw);
  return s;
}

Point2 antennaOf(const TractorState& s, const GpsParams& p) {
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  return {s.x + c * p.mount.xyz.x() - sn * p.mount.xyz.y(),
          s.y + sn * p.mount.xyz.x() + c * p.mount.xyz.y()};
}

Scenario withFault(const std::string& type, double start, double duration,
                   std::vector<double> magnitude = {}) {
  Scenario s;
  FaultSpec f;
  f.sensor = "gps";
  f.type = type;
  f.start = start;
  f.duration = duration;
  f.magnitude = std::move(magnitude);
  s.faults.push_back(f);
  return s;
}

struct ErrorStats {
  double mean_x = 0, mean_y = 0, std_x = 0, std_y = 0, std_up = 0, autocorr_tau_x = 0;
  int fixes = 0;
  int wrong_quality = 0;
};

/// Runs `seconds` of fixes at constant visibility and returns the error statistics.
ErrorStats runConstant(const GpsParams& p, double vis, double seconds, int expected_quality,
                       std::uint64_t seed) {
  GpsModel gps(p, seed);
  const Scenario none;
  const int n = static_cast<int>(seconds / kDt);
  std::vector<double> ex(n), ey(n), eu(n);
  ErrorStats st;
  for (int k = 0; k < n; ++k) {
    const TractorState truth = straightTruth(k * kDt);
    const GpsFixData fix = gps.sample(truth, vis, none);
    const Point2 e = fix.position - antennaOf(truth, p);
    ex[k] = e.x();
    ey[k] = e.y();
    eu[k] = fix.altitude - p.altitude;
    if (fix.quality != expected_quality) ++st.wrong_quality;
  }
  auto mean = [](const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m += x;
    return m / v.size();
  };
  auto stdev = [](const std::vector<double>& v, double m) {
    double s = 0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / (v.size() - 1));
  };
  st.fixes = n;
  st.mean_x = mean(ex);
  st.mean_y = mean(ey);
  st.std_x = stdev(ex, st.mean_x);
  st.std_y = stdev(ey, st.mean_y);
  st.std_up = stdev(eu, mean(eu));
  const int lag = static_cast<int>(std::lround(p.error_correlation_time / kDt));
  double num = 0, den = 0;
  for (int k = 0; k < n; ++k) {
    den += (ex[k] - st.mean_x) * (ex[k] - st.mean_x);
    if (k + lag < n) num += (ex[k] - st.mean_x) * (ex[k + lag] - st.mean_x);
  }
  st.autocorr_tau_x = num / den;
  return st;
}

/// Quality sequence for a visibility profile vis(t), 10 Hz over [0, seconds).
std::vector<int> qualities(GpsModel& gps, const std::function<double(double)>& vis,
                           double seconds) {
  const Scenario none;
  std::vector<int> q;
  for (int k = 0; k < static_cast<int>(seconds / kDt); ++k) {
    q.push_back(gps.sample(straightTruth(k * kDt), vis(k * kDt), none).quality);
  }
  return q;
}

int changes(const std::vector<int>& q) {
  int c = 0;
  for (std::size_t i = 1; i < q.size(); ++i) c += q[i] != q[i - 1];
  return c;
}

}  // namespace

TEST(GpsModel, RtkFixedErrorMatchesSigmaAndCorrelationTime) {
  const GpsParams p;  // sigma_rtk_fixed 0.02 m, tau 20 s
  const double T = 40000.0;
  const ErrorStats st = runConstant(p, 1.0, T, 4, 7);
  EXPECT_EQ(st.wrong_quality, 0);
  const double n_eff = T / (2.0 * p.error_correlation_time);  // 1000
  // Sample std of a Gaussian: relative sd 1 / sqrt(2 N_eff) = 2.2 %; 4 sigma.
  const double tol_std = 4.0 / std::sqrt(2.0 * n_eff);
  EXPECT_NEAR(st.std_x / p.sigma_rtk_fixed, 1.0, tol_std);
  EXPECT_NEAR(st.std_y / p.sigma_rtk_fixed, 1.0, tol_std);
  EXPECT_NEAR(st.std_up / (2.0 * p.sigma_rtk_fixed), 1.0, tol_std);  // vertical = 2 x
  // Mean: sd sigma / sqrt(N_eff) (= 0.6 mm); the lever arm (0.3 m rotated by yaw) would
  // show here as a 0.3 m bias if it were applied wrongly.
  const double tol_mean = 4.0 * p.sigma_rtk_fixed / std::sqrt(n_eff);
  EXPECT_NEAR(st.mean_x, 0.0, tol_mean);
  EXPECT_NEAR(st.mean_y, 0.0, tol_mean);
  // Autocorrelation at lag tau = exp(-1); Bartlett's formula for an AR(1) at lag tau gives
  // var ~ (tau / T) (1 - 3 e^-2) -> sd 0.017; 4 sigma.
  const double sd_r = std::sqrt(p.error_correlation_time / T * (1.0 - 3.0 * std::exp(-2.0)));
  EXPECT_NEAR(st.autocorr_tau_x, std::exp(-1.0), 4.0 * sd_r);
}

TEST(GpsModel, OpenSkyReportsRtkFixedWithGstAndHdop) {
  const GpsParams p;
  GpsModel gps(p, 3);
  const GpsFixData fix = gps.sample(straightTruth(0.0), 1.0, Scenario{});
  EXPECT_TRUE(fix.valid);
  EXPECT_EQ(fix.quality, 4);
  EXPECT_EQ(fix.satellites, 14);
  EXPECT_DOUBLE_EQ(fix.hdop, 0.5);
  EXPECT_DOUBLE_EQ(fix.sigma_east, p.sigma_rtk_fixed);
  EXPECT_DOUBLE_EQ(fix.sigma_north, p.sigma_rtk_fixed);
  EXPECT_DOUBLE_EQ(fix.sigma_up, 2.0 * p.sigma_rtk_fixed);
  EXPECT_DOUBLE_EQ(fix.stamp, 0.0);
}

TEST(GpsModel, LowerVisibilityGivesLowerQualitiesWithLargerErrorsInOrder) {
  const GpsParams p;
  // T = 4000 s -> N_eff = 100: relative sd of a std estimate 7 %, 4 sigma = 28 %.
  const double T = 4000.0, tol = 4.0 / std::sqrt(2.0 * T / (2.0 * p.error_correlation_time));
  const ErrorStats fixed = runConstant(p, 1.0, T, 4, 11);
  const ErrorStats flt = runConstant(p, 0.6, T, 5, 12);
  const ErrorStats dgps = runConstant(p, 0.45, T, 2, 13);
  const ErrorStats single = runConstant(p, 0.33, T, 1, 14);
  for (const ErrorStats* st : {&fixed, &flt, &dgps, &single}) EXPECT_EQ(st->wrong_quality, 0);
  EXPECT_NEAR(fixed.std_x / p.sigma_rtk_fixed, 1.0, tol);
  EXPECT_NEAR(flt.std_x / p.sigma_rtk_float, 1.0, tol);
  EXPECT_NEAR(dgps.std_x / p.sigma_dgps, 1.0, tol);
  EXPECT_NEAR(single.std_x / p.sigma_single, 1.0, tol);
  EXPECT_LT(fixed.std_x, flt.std_x);
  EXPECT_LT(flt.std_x, dgps.std_x);
  EXPECT_LT(dgps.std_x, single.std_x);
}

TEST(GpsModel, HdopGrowsAsSatellitesFall) {
  const GpsParams p;
  double last_hdop = 0.0;
  int last_sats = 100;
  for (double vis : {1.0, 0.8, 0.6, 0.45, 0.33}) {
    GpsModel gps(p, 5);
    const GpsFixData fix = gps.sample(straightTruth(0.0), vis, Scenario{});
    EXPECT_LT(fix.satellites, last_sats) << vis;
    EXPECT_GT(fix.hdop, last_hdop) << vis;
    EXPECT_EQ(fix.satellites, std::lround(14 * vis)) << vis;
    last_hdop = fix.hdop;
    last_sats = fix.satellites;
  }
  EXPECT_GT(last_hdop, 2.0);  // 5 satellites: a poor geometry
}

TEST(GpsModel, NoFixUnderDeepCanopyHoldsTheLastPositionWithoutSigmas) {
  const GpsParams p;
  GpsModel gps(p, 9);
  const Scenario none;
  gps.sample(straightTruth(0.0), 1.0, none);
  const GpsFixData before = gps.sample(straightTruth(0.1), 1.0, none);
  for (int k = 2; k < 100; ++k) {
    const GpsFixData fix = gps.sample(straightTruth(k * kDt), 0.1, none);  // 1 satellite
    EXPECT_TRUE(fix.valid);
    EXPECT_EQ(fix.quality, 0);
    EXPECT_LT(fix.satellites, 4);
    EXPECT_TRUE(std::isnan(fix.sigma_east));
    EXPECT_GT(fix.hdop, 50.0);
    EXPECT_EQ(fix.position, before.position);
  }
}

TEST(GpsModel, QualityDoesNotFlickerUnderVisibilityJitteringAroundAThreshold) {
  const GpsParams p;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> jitter(-0.04, 0.04);
  // Around the RTK-fixed threshold (0.75), starting fixed: without hysteresis the quality
  // would switch on about half of the 3000 fixes.
  GpsModel a(p, 21);
  const auto qa = qualities(
      a, [&](double t) { return t < 1.0 ? 1.0 : 0.75 + jitter(rng); }, 300);
  EXPECT_LE(changes(qa), 2);
  EXPECT_EQ(qa.back(), 4);
  // The same, starting in RTK float: the fix is never confirmed long enough to be reported.
  GpsModel b(p, 22);
  const auto qb = qualities(
      b, [&](double t) { return t < 1.0 ? 0.6 : 0.75 + jitter(rng); }, 300);
  EXPECT_LE(changes(qb), 2);
  // Around the float threshold (0.5) from DGPS.
  GpsModel c(p, 23);
  const auto qc = qualities(
      c, [&](double t) { return t < 1.0 ? 0.45 : 0.5 + jitter(rng); }, 300);
  EXPECT_LE(changes(qc), 2);
}

TEST(GpsModel, RtkFixIsLostAtOnceAndReacquiredAfterFiveToTenSeconds) {
  const GpsParams p;
  std::vector<double> reacquire;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    GpsModel gps(p, seed);
    const auto q = qualities(
        gps, [](double t) { return (t >= 10.0 && t < 40.0) ? 0.6 : 1.0; }, 60);
    EXPECT_EQ(q[99], 4);
    EXPECT_EQ(q[100], 5) << "the fix is lost with the first shaded fix";
    int back = -1;
    for (std::size_t k = 400; k < q.size(); ++k) {
      if (q[k] == 4) {
        back = static_cast<int>(k);
        break;
      }
      EXPECT_EQ(q[k], 5);
    }
    ASSERT_GE(back, 0);
    const double dt = (back - 400) * kDt;
    EXPECT_GE(dt, 5.0 - 1e-9);
    EXPECT_LE(dt, 10.0 + kDt);  // the fix after the drawn dwell
    reacquire.push_back(dt);
  }
  const auto [lo, hi] = std::minmax_element(reacquire.begin(), reacquire.end());
  EXPECT_GT(*hi - *lo, 1.0) << "the re-acquisition time is random";
}

TEST(GpsModel, LeavingDeepShadeClimbsThroughTheQualities) {
  GpsParams p;
  p.artifact_rate_per_exit = 0.0;  // a freeze artifact would hide the first steps
  GpsModel gps(p, 4);
  const auto q = qualities(
      gps, [](double t) { return t < 10.0 ? 0.1 : 1.0; }, 40);
  // 0 -> 1 after 1 s, -> 2 after 1 s more, -> 5 after 2 s more, -> 4 after 5..10 s more.
  std::vector<int> order;
  std::vector<double> when;
  for (std::size_t k = 0; k < q.size(); ++k) {
    if (k == 0 || q[k] != q[k - 1]) {
      order.push_back(q[k]);
      when.push_back(k * kDt);
    }
  }
  ASSERT_EQ(order, (std::vector<int>{0, 1, 2, 5, 4}));
  EXPECT_NEAR(when[1] - 10.0, 1.0, 1e-6);
  EXPECT_NEAR(when[2] - when[1], 1.0, 1e-6);
  EXPECT_NEAR(when[3] - when[2], 2.0, 1e-6);
  EXPECT_GE(when[4] - when[3], 5.0 - 1e-6);
  EXPECT_LE(when[4] - when[3], 10.0 + kDt);
}

namespace {

/// Runs a model with `scenario` and a fault-free twin (same seed) over a visibility profile
/// that goes through shade (quality changes, artifacts); returns both fix sequences.
void runTwins(const GpsParams& p, const Scenario& scenario, double seconds, std::uint64_t seed,
              std::vector<GpsFixData>& faulty, std::vector<GpsFixData>& clean) {
  GpsModel a(p, seed), b(p, seed);
  const Scenario none;
  for (int k = 0; k < static_cast<int>(seconds / kDt); ++k) {
    const double t = k * kDt;
    const double vis = 0.6 + 0.4 * std::sin(0.15 * t);  // 0.2 .. 1.0
    faulty.push_back(a.sample(straightTruth(t), vis, scenario));
    clean.push_back(b.sample(straightTruth(t), vis, none));
  }
}

}  // namespace

TEST(GpsModel, ScriptedStepAddsExactlyTheOffsetInsideTheWindow) {
  GpsParams p;
  p.artifact_rate_per_exit = 1.0;  // artifacts too: the step must add on top of them
  std::vector<GpsFixData> faulty, clean;
  runTwins(p, withFault("step", 30.0, 8.0, {1.5, -0.5}), 80.0, 31, faulty, clean);
  for (std::size_t k = 0; k < faulty.size(); ++k) {
    const double t = k * kDt;
    const Point2 d = faulty[k].position - clean[k].position;
    ASSERT_TRUE(faulty[k].valid);
    if (t >= 30.0 && t < 38.0) {
      EXPECT_NEAR(d.x(), 1.5, 1e-9) << t;
      EXPECT_NEAR(d.y(), -0.5, 1e-9) << t;
    } else {
      EXPECT_EQ(d.norm(), 0.0) << t;
    }
    EXPECT_EQ(faulty[k].quality, clean[k].quality);  // the receiver does not notice
  }
}

TEST(GpsModel, ScriptedRampDriftsLinearlyFromZeroInsideTheWindow) {
  GpsParams p;
  p.artifact_rate_per_exit = 1.0;  // on top of the receiver's own artifacts
  std::vector<GpsFixData> faulty, clean;
  runTwins(p, withFault("ramp", 20.0, 25.0, {0.02, -0.01}), 60.0, 33, faulty, clean);
  for (std::size_t k = 0; k < faulty.size(); ++k) {
    const double t = k * kDt;
    const Point2 d = faulty[k].position - clean[k].position;
    if (t >= 20.0 && t < 45.0) {
      EXPECT_NEAR(d.x(), 0.02 * (t - 20.0), 1e-9) << t;
      EXPECT_NEAR(d.y(), -0.01 * (t - 20.0), 1e-9) << t;
    } else {
      EXPECT_EQ(d.norm(), 0.0) << t;  // gone at once when it ends
    }
    EXPECT_EQ(faulty[k].quality, clean[k].quality);
  }
}

TEST(GpsModel, ScriptedFreezeRepeatsTheLastFixWithFreshStamps) {
  const GpsParams p;
  std::vector<GpsFixData> faulty, clean;
  runTwins(p, withFault("freeze", 20.0, 5.0), 40.0, 32, faulty, clean);
  const GpsFixData& last = faulty[199];  // t = 19.9, the last fix before the freeze
  for (std::size_t k = 200; k < 250; ++k) {
    EXPECT_EQ(faulty[k].position, last.position) << k;
    EXPECT_EQ(faulty[k].quality, last.quality);
    EXPECT_TRUE(faulty[k].valid);
    EXPECT_DOUBLE_EQ(faulty[k].stamp, k * kDt);
  }
  EXPECT_NE(clean[249].position, last.position);  // the receiver did move meanwhile
  for (std::size_t k = 250; k < faulty.size(); ++k) {
    EXPECT_EQ(faulty[k].position, clean[k].position) << k;
  }
}

TEST(GpsModel, ScriptedDropoutIsInvalidExactlyInTheWindow) {
  const GpsParams p;
  std::vector<GpsFixData> faulty, clean;
  runTwins(p, withFault("dropout", 12.3, 4.0), 30.0, 33, faulty, clean);
  for (std::size_t k = 0; k < faulty.size(); ++k) {
    const double t = k * kDt;
    EXPECT_EQ(faulty[k].valid, !(t >= 12.3 && t < 12.3 + 4.0)) << t;
    if (faulty[k].valid) EXPECT_EQ(faulty[k].position, clean[k].position) << t;
  }
}

TEST(GpsModel, ScriptedNoiseAddsWhiteNoiseOfTheGivenSigma) {
  const GpsParams p;
  std::vector<GpsFixData> faulty, clean;
  runTwins(p, withFault("noise", 10.0, 100.0, {0.5}), 120.0, 34, faulty, clean);
  std::vector<double> dx;
  for (std::size_t k = 0; k < faulty.size(); ++k) {
    const double t = k * kDt;
    const Point2 d = faulty[k].position - clean[k].position;
    if (t >= 10.0 && t < 110.0) {
      dx.push_back(d.x());
      dx.push_back(d.y());
    } else {
      EXPECT_EQ(d.norm(), 0.0);
    }
  }
  double ss = 0, lag1 = 0;
  for (std::size_t i = 0; i < dx.size(); ++i) {
    ss += dx[i] * dx[i];
    if (i + 2 < dx.size()) lag1 += dx[i] * dx[i + 2];  // same axis, next fix
  }
  const double n = dx.size();  // 2000 independent samples
  EXPECT_NEAR(std::sqrt(ss / n) / 0.5, 1.0, 4.0 / std::sqrt(2.0 * n));
  EXPECT_NEAR(lag1 / ss, 0.0, 4.0 / std::sqrt(n / 2.0));  // white: no correlation
}

namespace {

enum class Artifact { kNone, kJump, kFreeze, kOther };

/// Shade (vis 0.2) for 20 s, then open sky: classifies what happened after the exit by
/// comparing with a twin that has no artifacts (same seed, same draws).
Artifact artifactOnExit(GpsParams p, std::uint64_t seed, double low_vis = 0.2) {
  GpsParams p0 = p;
  p0.artifact_rate_per_exit = 0.0;
  GpsModel a(p, seed), b(p0, seed);
  const Scenario none;
  std::vector<GpsFixData> fa, fb;
  for (int k = 0; k < 300; ++k) {
    const double t = k * kDt;
    const double vis = t < 20.0 ? low_vis : 1.0;
    fa.push_back(a.sample(straightTruth(t), vis, none));
    fb.push_back(b.sample(straightTruth(t), vis, none));
  }
  const int exit = 200;
  for (int k = 0; k < exit; ++k) {
    if (fa[k].position != fb[k].position) return Artifact::kOther;  // nothing before the exit
  }
  // Freeze: the fix before the exit repeated for freeze_duration, then the normal output.
  const int n_frozen = static_cast<int>(std::lround(p.freeze_duration / kDt));
  bool frozen = true;
  for (int k = exit; k < exit + n_frozen; ++k) {
    frozen = frozen && fa[k].position == fa[exit - 1].position &&
             fa[k].quality == fa[exit - 1].quality && fa[k].satellites == fa[exit - 1].satellites;
  }
  bool resumed = true;
  for (int k = exit + n_frozen; k < 300; ++k) resumed = resumed && fa[k].position == fb[k].position;
  if (frozen && resumed) return Artifact::kFreeze;
  const Point2 d0 = fa[exit].position - fb[exit].position;
  if (d0.norm() > 0.0) {  // (a freeze differs here too, the tractor moves: checked above)
    // Jump: ~jump_magnitude at the exit, same direction, decaying (tau 1 s) to < 1 % in 5 s.
    const Point2 d2 = fa[exit + 20].position - fb[exit + 20].position;
    const Point2 d6 = fa[exit + 60].position - fb[exit + 60].position;
    const bool ok = d0.norm() > 0.6 * p.jump_magnitude && d0.norm() < 1.4 * p.jump_magnitude &&
                    std::abs(d2.norm() / d0.norm() - std::exp(-2.0)) < 1e-6 &&
                    d2.normalized().dot(d0.normalized()) > 0.999999 && d6.norm() == 0.0;
    return ok ? Artifact::kJump : Artifact::kOther;
  }
  for (int k = exit; k < 300; ++k) {
    if (fa[k].position != fb[k].position) return Artifact::kOther;
  }
  return Artifact::kNone;
}

}  // namespace

TEST(GpsModel, LeavingTheCanopyAlwaysGivesAJumpOrAFreezeAtRateOne) {
  GpsParams p;
  p.artifact_rate_per_exit = 1.0;
  int jumps = 0, freezes = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    for (double low : {0.2, 0.45}) {  // from no fix and from DGPS shade
      const Artifact a = artifactOnExit(p, seed, low);
      EXPECT_TRUE(a == Artifact::kJump || a == Artifact::kFreeze) << seed << " " << low;
      jumps += a == Artifact::kJump;
      freezes += a == Artifact::kFreeze;
    }
  }
  // Each kind with probability 1/2: 80 trials, 4 sigma = 18 around 40.
  EXPECT_NEAR(jumps, 40, 18);
  EXPECT_NEAR(freezes, 40, 18);
}

TEST(GpsModel, ArtifactRateMatchesTheProbabilityPerExit) {
  GpsParams p;
  p.artifact_rate_per_exit = 0.3;
  int artifacts = 0;
  const int n = 200;
  for (std::uint64_t seed = 100; seed < 100 + n; ++seed) {
    const Artifact a = artifactOnExit(p, seed);
    ASSERT_NE(a, Artifact::kOther) << seed;
    artifacts += a != Artifact::kNone;
  }
  // Binomial(200, 0.3): mean 60, sd 6.5; 4 sigma.
  EXPECT_NEAR(artifacts, 0.3 * n, 4.0 * std::sqrt(n * 0.3 * 0.7));
  // And none in the open field (no shade, hence no exit), even at rate 1.
  GpsParams p1 = p, p0 = p;
  p1.artifact_rate_per_exit = 1.0;
  p0.artifact_rate_per_exit = 0.0;
  GpsModel a(p1, 5), b(p0, 5);
  for (int k = 0; k < 300; ++k) {
    const double vis = 0.8 + 0.2 * std::sin(0.3 * k * kDt);  // 0.6 .. 1.0: never in shade
    EXPECT_EQ(a.sample(straightTruth(k * kDt), vis, Scenario{}).position,
              b.sample(straightTruth(k * kDt), vis, Scenario{}).position);
  }
}

TEST(GpsModel, SameSeedSameFixesOtherSeedOtherFixes) {
  const GpsParams p;
  std::vector<GpsFixData> a1, a2, b1, b2, c1, c2;
  const Scenario none;
  runTwins(p, none, 100.0, 77, a1, a2);
  runTwins(p, none, 100.0, 77, b1, b2);
  runTwins(p, none, 100.0, 78, c1, c2);
  int differ = 0;
  for (std::size_t k = 0; k < a1.size(); ++k) {
    EXPECT_EQ(a1[k].position, b1[k].position);
    EXPECT_EQ(a1[k].quality, b1[k].quality);
    EXPECT_EQ(a1[k].satellites, b1[k].satellites);
    differ += a1[k].position != c1[k].position;
  }
  EXPECT_GT(differ, static_cast<int>(a1.size()) / 2);
}
