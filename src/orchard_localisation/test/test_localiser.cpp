// The localiser pipeline (localiser.hpp) on synthetic driving with exact measurements:
// convergence on a straight line and a circle, a GPS step excluded and re-included after
// the hold time, NaN and stale inputs never fused, reordering of inputs, and the three
// variants on the same GPS step. Deterministic (no random numbers), fast.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_common/geometry.hpp"
#include "orchard_localisation/localiser.hpp"
#include "orchard_localisation/residuals.hpp"
#include "orchard_map/orchard_map.hpp"

using namespace orchard_localisation;

namespace {

const std::string kRepo = ORCHARD_REPO_DIR;
const std::string kConfig = ORCHARD_CONFIG_DIR;

std::shared_ptr<const orchard_map::OrchardMap> theMap() {
  static auto m = std::make_shared<const orchard_map::OrchardMap>(
      orchard_map::OrchardMap::loadFile(kRepo + "/maps/default_orchard.yaml"));
  return m;
}

LocaliserConfig config(FusionVariant v = FusionVariant::kSupervised) {
  LocaliserConfig c;
  c.variant = v;
  c.constraint_model_file = kConfig + "/tractor_model.yaml";
  c.supervisor_file = kConfig + "/localisation_supervisor.yaml";
  c.residuals_file = kConfig + "/residuals.yaml";
  c.reorder_delay = 0.0;
  return c;
}

// Exact sensors of a tractor driving at speed v with turn rate w (open field, no laser):
// gyro 100 Hz, encoders and steering 50 Hz, GPS 10 Hz (antenna 0.3 m ahead, sigma 2 cm).
struct Drive {
  double v = 1.5, w = 0.0;
  double x = -40.0, y = -20.0, psi = 0.3;  // open field south-west of the orchard
  double t = 0.0, left = 0.0, right = 0.0;
  double skip_gps_until = -1.0;  // no GPS fixes stamped at or before this
  double gps_sigma = 0.02;       // reported sigma of every fix
  int gps_quality = 4;           // GGA quality of every fix
  // Sensor faults as functions of time: gyro bias, steering offset, encoder scale.
  std::function<double(double)> gyro_fault = [](double) { return 0.0; };
  std::function<double(double)> steering_fault = [](double) { return 0.0; };
  std::function<double(double)> encoder_fault = [](double) { return 1.0; };
  std::function<Eigen::Vector2d(double)> gps_offset = [](double) { return Eigen::Vector2d(0, 0); };
  double gps_delay = 0.0;  // fixes are delivered this long after their stamp (a loaded machine)
  bool flush = true;       // flush the localiser up to the current time after every step
  // Gyro messages stamped in [hold_from, hold_to) are held back and delivered in a burst at
  // hold_to (a stalled stream); with hold_to = infinity the gyro falls silent at hold_from.
  double hold_from = 1e9, hold_to = 1e9;
  std::vector<std::pair<double, double>> held_gyro;
  std::vector<std::pair<double, Eigen::Vector2d>> pending_gps;
  double metresPerCount(const LocaliserConfig& c) const {
    return 2.0 * M_PI * c.wheel_radius / c.counts_per_rev;
  }
  Eigen::Vector2d antenna() const { return {x + 0.3 * std::cos(psi), y + 0.3 * std::sin(psi)}; }
  // Runs to `until`, feeding `loc`; `each` is called after every GPS fix.
  void run(Localiser& loc, double until, const std::function<void()>& each = nullptr) {
    const double dt = 0.01;
    const LocaliserConfig& c = loc.config();
    while (t < until - 1e-9) {
      // Exact arc step.
      const double ds = v * dt, dpsi = w * dt;
      const double chord = std::abs(dpsi) < 1e-12 ? ds : ds * std::sin(dpsi / 2) / (dpsi / 2);
      x += chord * std::cos(psi + dpsi / 2);
      y += chord * std::sin(psi + dpsi / 2);
      psi = orchard_common::wrapAngle(psi + dpsi);
      left += (ds - w * dt * c.track_width / 2) * encoder_fault(t);
      right += (ds + w * dt * c.track_width / 2) * encoder_fault(t);
      t += dt;
      const long k = std::lround(t * 100);
      if (t >= hold_from && t < hold_to) {
        held_gyro.emplace_back(t, w + gyro_fault(t));
      } else {
        for (const auto& [stamp, rate] : held_gyro) loc.addGyro(stamp, rate);
        held_gyro.clear();
        loc.addGyro(t, w + gyro_fault(t));
      }
      if (k % 2 == 0) {
        const double q = metresPerCount(c);
        loc.addEncoders(t, std::llround(left / q), std::llround(right / q));
        const double steer = v == 0.0 ? 0.0 : std::atan(w * c.ekf.wheelbase / v);
        loc.addSteering(t, steer + steering_fault(t));
      }
      if (k % 10 == 0 && t > skip_gps_until) pending_gps.emplace_back(t, antenna() + gps_offset(t));
      while (!pending_gps.empty() && pending_gps.front().first + gps_delay <= t + 1e-9) {
        loc.addGps(pending_gps.front().first, pending_gps.front().second,
                   gps_sigma * gps_sigma * Eigen::Matrix2d::Identity(), gps_quality);
        pending_gps.erase(pending_gps.begin());
      }
      if (flush) loc.flush(t);
      if (k % 10 == 0 && each) each();
    }
  }
  // Delivers the fixes still delayed.
  void drain(Localiser& loc) {
    for (const auto& [stamp, p] : pending_gps)
      loc.addGps(stamp, p, gps_sigma * gps_sigma * Eigen::Matrix2d::Identity(), gps_quality);
    pending_gps.clear();
  }
  double posError(const Localiser& loc) const {
    const auto e = loc.estimate();
    return std::hypot(e.pose.x() - x, e.pose.y() - y);
  }
  double headingError(const Localiser& loc) const {
    return std::abs(orchard_common::wrapAngle(loc.estimate().pose.z() - psi));
  }
};

// Explicit initialisation `ahead` metres along the track from the truth, at 5 cm sigma.
void initialiseConfidently(Localiser& loc, const Drive& d, double ahead) {
  loc.initialise(
      0.0, Eigen::Vector3d(d.x + ahead * std::cos(d.psi), d.y + ahead * std::sin(d.psi), d.psi),
      Eigen::Vector3d(0.05 * 0.05, 0.05 * 0.05, 1e-4).asDiagonal());
}

bool gpsValid(const Localiser& loc) {
  const auto& s = loc.supervisor();
  return s.validity()[*s.model().sensorIndex("gps")];
}

}  // namespace

TEST(Localiser, InitialisesFromGpsAndConvergesOnAStraightLine) {
  Localiser loc(theMap(), config());
  loc.setSemanticState(0.0, "open_field");
  Drive d;
  d.run(loc, 1.0);
  EXPECT_FALSE(loc.initialised());  // 1.5 m driven < init_distance (3 m)
  d.run(loc, 30.0);
  ASSERT_TRUE(loc.initialised());
  EXPECT_TRUE(loc.estimate().valid);
  // Exact measurements: errors from count quantisation (1.3 mm) and the filter's noise model
  // only; 2 cm is the GPS sigma the filter is told.
  EXPECT_LT(d.posError(loc), 0.02);
  EXPECT_LT(d.headingError(loc), 0.005);  // 0.3 deg
  EXPECT_EQ(loc.supervisor().mode(), "full");
  for (const auto& r : loc.residuals()) EXPECT_FALSE(r.alarm) << r.name;
  EXPECT_EQ(loc.counters("gps").non_finite, 0);
  EXPECT_GT(loc.counters("gps").fused, 250);
}

TEST(Localiser, ConvergesOnACircleFromAnExplicitInitialisation) {
  Localiser loc(theMap(), config());
  loc.setSemanticState(0.0, "open_field");
  Drive d;
  d.w = 1.5 / 8.0;  // radius 8 m
  // Explicit initialisation 0.5 m and 3 deg off.
  loc.initialise(0.0, Eigen::Vector3d(d.x + 0.5, d.y - 0.3, d.psi + 0.05),
                 Eigen::Vector3d(0.25, 0.25, 0.01).asDiagonal());
  d.run(loc, 40.0);
  EXPECT_LT(d.posError(loc), 0.02);
  EXPECT_LT(d.headingError(loc), 0.005);
  EXPECT_NEAR(loc.estimate().yaw_rate, d.w, 0.01);
  EXPECT_NEAR(loc.estimate().speed, d.v, 0.02);
  for (const auto& r : loc.residuals()) EXPECT_FALSE(r.alarm) << r.name;
}

// An operator pose (/initialpose) is accepted before initialisation and standing, refused
// while the tractor moves (it would teleport the estimate under it).
TEST(Localiser, OperatorPoseOnlyStandingOrBeforeInitialisation) {
  Localiser loc(theMap(), config());
  loc.setSemanticState(0.0, "open_field");
  EXPECT_FALSE(loc.initialPoseRefusal(0.1)) << "not initialised yet";
  Drive d;  // 1.5 m/s straight
  d.run(loc, 30.0);
  ASSERT_TRUE(loc.initialised());
  const auto why = loc.initialPoseRefusal(0.1);
  ASSERT_TRUE(why);
  EXPECT_NE(why->find("moving (1."), std::string::npos) << *why;  // ~1.5 m/s
  EXPECT_NE(why->find("mode full"), std::string::npos) << *why;
  EXPECT_FALSE(loc.initialPoseRefusal(2.0)) << "below a 2 m/s limit";
  d.v = 0.0;  // stands still
  d.run(loc, 35.0);
  EXPECT_FALSE(loc.initialPoseRefusal(0.1)) << *loc.initialPoseRefusal(0.1);
}

// A 2 m GPS step from 20 s to 28 s: the supervised localiser excludes the GPS on the first
// bad fix (its innovation alone isolates it), keeps the pose by dead reckoning (exact
// odometry: error well under 10 cm), and re-includes the GPS once H0 has held for the hold
// time (5 s in localisation_supervisor.yaml) after the step ends.
TEST(Localiser, GpsStepIsExcludedAndReincludedAfterTheHoldTime) {
  Localiser loc(theMap(), config());
  loc.setSemanticState(0.0, "open_field");
  Drive d;
  d.gps_offset = [](double t) {
    return t >= 20.0 && t < 28.0 ? Eigen::Vector2d(0.0, 2.0) : Eigen::Vector2d(0.0, 0.0);
  };
  d.run(loc, 19.95);
  ASSERT_TRUE(gpsValid(loc));
  double worst = 0.0, excluded_at = -1.0, reincluded_at = -1.0;
  d.run(loc, 45.0, [&] {
    if (d.t >= 20.0 && d.t < 28.0) worst = std::max(worst, d.posError(loc));
    if (!gpsValid(loc) && excluded_at < 0) excluded_at = d.t;
    if (excluded_at > 0 && gpsValid(loc) && reincluded_at < 0) reincluded_at = d.t;
  });
  EXPECT_NEAR(excluded_at, 20.0, 0.05);  // the first faulty fix (10 Hz)
  EXPECT_LT(worst, 0.05);
  const double hold =
      loc.supervisor().model().holdTimes()[*loc.supervisor().model().sensorIndex("gps")];
  EXPECT_GE(reincluded_at, 28.0 + hold);
  // + the tests' own return to H0: the capped statistics fall below their lower threshold
  // within a few samples (the 1 Hz speed residual: 3 s) and then hold 1 s.
  EXPECT_LE(reincluded_at, 28.0 + hold + 4.5);
  EXPECT_GT(loc.counters("gps").excluded, 75);
  EXPECT_LT(d.posError(loc), 0.03);
  EXPECT_EQ(loc.supervisor().mode(), "full");
}

// Single-point fixes (sigma 2.5 m) whose error is a slow process: here a constant 2 m
// offset for 30 s, one realisation of a receiver's Gauss-Markov error, and no white noise at
// all. Taken as white noise (gps_bias_share 0, nothing measured), 300 fixes drag the estimate
// most of the way to the offset while its covariance claims about a decimetre. With the GNSS
// error state, and the white part measured from consecutive fixes (here: none), the offset
// goes into the error state: the estimate stays on the odometry, consistent with its
// covariance.
TEST(Localiser, CorrelatedGpsErrorIsNotCountedAsWhiteNoise) {
  auto run = [](bool white, double* nees, double* white_sigma) {
    LocaliserConfig c = config();
    if (white) {
      c.gps_bias_share = 0.0;
      c.gps_white_adapt_fixes = 0.0;
    }
    Localiser loc(theMap(), c);
    loc.setSemanticState(0.0, "open_field");
    Drive d;
    d.gps_sigma = 2.5;
    d.gps_quality = 1;
    d.gps_offset = [](double) { return Eigen::Vector2d(0.0, 2.0); };
    initialiseConfidently(loc, d, 0.0);
    d.run(loc, 30.0);
    const auto e = loc.estimate();
    const Eigen::Vector2d err(e.pose.x() - d.x, e.pose.y() - d.y);
    *nees = err.dot(e.covariance.topLeftCorner<2, 2>().inverse() * err);
    *white_sigma = loc.gpsWhiteSigma(1);
    EXPECT_TRUE(gpsValid(loc));  // 2 m against 2.5 m sigma: no alarm either way
    return err.norm();
  };
  double nees_white = 0.0, nees_model = 0.0, sw = 0.0, sm = 0.0;
  const double white = run(true, &nees_white, &sw);
  const double model = run(false, &nees_model, &sm);
  EXPECT_GT(white, 0.8);
  EXPECT_GT(nees_white, 9.21);    // beyond the 99 % ellipse it reports
  EXPECT_LT(model, 0.5 * white);  // the rest is the model's own uncertainty: consistent
  EXPECT_LT(nees_model, 9.21);
  // Fixes that move exactly with the odometry have no white noise: the prior (0.79 m, a
  // tenth of the variance) is averaged away over the 290 fixes, to 0.79 / sqrt(291).
  EXPECT_LT(sm, 0.05);
  EXPECT_NEAR(sw, 2.5, 1e-9);  // share 0, nothing measured: all of the reported sigma
}

// The white share of the GNSS noise is measured: RTK-fixed fixes with 1 cm of white noise on
// a 2 cm reported sigma give 1 cm within the estimator's scatter (100 fixes averaged:
// +-15 %), and a 0.5 m jump among them (a fault, not noise) is left out.
TEST(Localiser, MeasuresTheWhiteShareOfTheGnssNoise) {
  LocaliserConfig c = config();
  Localiser loc(theMap(), c);
  loc.setSemanticState(0.0, "open_field");
  Drive d;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  d.gps_offset = [&](double t) -> Eigen::Vector2d {
    const Eigen::Vector2d jump(t > 40.0 && t < 40.15 ? 0.5 : 0.0, 0.0);
    return Eigen::Vector2d(0.01 * n01(rng), 0.01 * n01(rng)) + jump;
  };
  initialiseConfidently(loc, d, 0.0);
  d.run(loc, 60.0);
  EXPECT_NEAR(loc.gpsWhiteSigma(4), 0.01, 0.0025);
}

TEST(Localiser, TheThreeVariantsDifferOnTheSameGpsStep) {
  double worst[3] = {0, 0, 0};
  long gated[3], excluded[3];
  const FusionVariant vs[3] = {FusionVariant::kSupervised, FusionVariant::kUnsupervised,
                               FusionVariant::kGated};
  for (int i = 0; i < 3; ++i) {
    Localiser loc(theMap(), config(vs[i]));
    loc.setSemanticState(0.0, "open_field");
    Drive d;
    d.gps_offset = [](double t) {
      return t >= 20.0 && t < 40.0 ? Eigen::Vector2d(0.0, 0.4) : Eigen::Vector2d(0.0, 0.0);
    };
    d.run(loc, 45.0, [&] {
      if (d.t >= 20.0 && d.t < 40.0) worst[i] = std::max(worst[i], d.posError(loc));
    });
    gated[i] = loc.counters("gps").gated;
    excluded[i] = loc.counters("gps").excluded;
  }
  // Supervised: excluded, dead reckoning holds the pose.
  EXPECT_LT(worst[0], 0.05);
  EXPECT_GT(excluded[0], 150);
  EXPECT_EQ(gated[0], 0);
  // Unsupervised: follows the 0.4 m step.
  EXPECT_GT(worst[1], 0.3);
  EXPECT_EQ(excluded[1], 0);
  EXPECT_EQ(gated[1], 0);
  // Gated: rejects the first fixes (NIS ~ 400 > 13.8), but the dead-reckoning covariance
  // grows while it rejects, and the step is eventually accepted: it ends up on the step.
  EXPECT_GT(gated[2], 0);
  EXPECT_EQ(excluded[2], 0);
  EXPECT_GT(worst[2], 0.3);
}

// Odometry faults from 20 s on, exact measurements otherwise: the faulty sensor (and only
// it) is excluded. Magnitudes as in the benchmark scenarios (issue 5): gyro bias 0.015 rad/s
// (5 sigma of turn_gyro_steering's 0.003 rad/s), steering offset 0.04 rad (v 0.04 / L =
// 0.032 rad/s), encoder scale 1.05 (7.5 cm per 1 s window vs ~1.6 cm).
TEST(Localiser, EachOdometryFaultExcludesOnlyTheFaultySensor) {
  for (const std::string faulty : {"gyro", "steering", "encoder"}) {
    Localiser loc(theMap(), config());
    loc.setSemanticState(0.0, "headland");
    Drive d;
    d.w = 0.02;
    if (faulty == "gyro") d.gyro_fault = [](double t) { return t >= 20.0 ? 0.015 : 0.0; };
    if (faulty == "steering") d.steering_fault = [](double t) { return t >= 20.0 ? 0.04 : 0.0; };
    if (faulty == "encoder") d.encoder_fault = [](double t) { return t >= 20.0 ? 1.05 : 1.0; };
    std::set<std::string> excluded;
    double first = -1.0;
    const auto& sup = loc.supervisor();
    d.run(loc, 40.0, [&] {
      for (std::size_t i = 0; i < sup.model().sensors().size(); ++i)
        if (!sup.validity()[i]) {
          excluded.insert(sup.model().sensors()[i]);
          if (first < 0) first = d.t;
        }
    });
    EXPECT_EQ(excluded, std::set<std::string>{faulty}) << faulty;
    EXPECT_GE(first, 20.0) << faulty;
    // Detection within a few samples of the residuals (10 Hz turn rates, 5 s speed
    // windows: the first full window after the onset ends by 25 s, two windows alarm).
    EXPECT_LE(first, faulty == "encoder" ? 31.0 : 22.0) << faulty;
    EXPECT_TRUE(loc.estimate().valid);
    // The residual set follows the exclusion: no residual reading the faulty sensor is
    // active, and the set is compared with the structure of the remaining sensors.
    const VariantIsolability v = loc.residualSet();
    EXPECT_EQ(std::find(v.present.begin(), v.present.end(), faulty), v.present.end()) << faulty;
    const auto& rm = loc.residualModel();
    for (const auto& name : v.active) {
      const auto& sensors = rm.residuals[*rm.residualIndex(name)].sensors;
      EXPECT_EQ(std::find(sensors.begin(), sensors.end(), faulty), sensors.end())
          << name << " active with " << faulty << " excluded";
    }
    if (faulty == "encoder") {
      // Without the wheel distances every shipped residual is gone in the headland (all read
      // m1). The structure still has {m2, m4, c3, c7} (dL is one node: c7 would have to give
      // it, but it gives only the wheels' difference), reported as a shortfall.
      EXPECT_TRUE(v.active.empty());
      EXPECT_FALSE(v.complete);
    } else {
      EXPECT_FALSE(v.active.empty()) << faulty;  // gps_innovation at least
    }
  }
}

TEST(Localiser, NanAndStaleInputsAreNeverFused) {
  LocaliserConfig c = config();
  c.history_length = 0.3;
  Localiser loc(theMap(), c);
  loc.setSemanticState(0.0, "open_field");
  Drive d;
  d.run(loc, 20.0);
  ASSERT_TRUE(loc.initialised());
  const auto before = loc.estimate();
  const long fused = loc.counters("gps").fused;
  const double nan = std::nan("");
  loc.addGps(20.0, Eigen::Vector2d(nan, 0.0), Eigen::Matrix2d::Identity(), 4);
  loc.addGps(20.0, d.antenna(), Eigen::Matrix2d::Constant(nan), 4);
  loc.addGyro(20.0, nan);
  loc.addSteering(20.0, std::numeric_limits<double>::infinity());
  loc.addGps(nan, d.antenna(), Eigen::Matrix2d::Identity(), 4);
  loc.addGps(19.5, d.antenna() + Eigen::Vector2d(3.0, 0.0), Eigen::Matrix2d::Identity() * 1e-4,
             4);  // stale: older than the filter history (0.3 s)
  loc.flush(20.0);
  EXPECT_EQ(loc.counters("gps").non_finite, 3);
  EXPECT_EQ(loc.counters("gyro").non_finite, 1);
  EXPECT_EQ(loc.counters("steering").non_finite, 1);
  EXPECT_EQ(loc.counters("gps").stale, 1);
  EXPECT_EQ(loc.counters("gps").fused, fused);
  const auto after = loc.estimate();
  EXPECT_TRUE(after.pose.allFinite());
  EXPECT_EQ(after.pose, before.pose);
  d.run(loc, 25.0);
  EXPECT_LT(d.posError(loc), 0.02);
}

TEST(Localiser, InputsOutOfOrderWithinTheReorderDelayAreProcessedInStampOrder) {
  LocaliserConfig c = config();
  c.reorder_delay = 0.05;
  c.history_length = 0.3;
  Localiser in_order(theMap(), c), shuffled(theMap(), c);
  Drive d1, d2;
  for (Localiser* l : {&in_order, &shuffled}) l->setSemanticState(0.0, "open_field");
  d1.run(in_order, 10.0);
  d2.run(shuffled, 10.0);
  // The next 0.1 s: `shuffled` gets the GPS fix of 10.1 s first, then the gyro/encoder
  // messages of 10.01 ... 10.1 s (all within the reorder delay of the newest stamp? no:
  // the newest is 10.1, so those older than 10.05 would be stale). Deliver the fix 0.04 s
  // early instead: before the messages of 10.07 ... 10.1 s.
  const Eigen::Matrix2d R = 0.02 * 0.02 * Eigen::Matrix2d::Identity();
  Drive probe = d1;
  probe.run(in_order, 10.06);
  d2.run(shuffled, 10.06);
  Drive at = probe;
  at.run(in_order, 10.1);  // in_order: everything in stamp order (GPS at 10.1 included)
  shuffled.addGps(10.1, at.antenna(), R, 4);
  d2.gps_offset = [](double) { return Eigen::Vector2d(0.0, 0.0); };
  d2.skip_gps_until = 10.1 + 1e-6;
  d2.run(shuffled, 10.1);  // the same gyro/encoder/steering, without the GPS of 10.1 again
  in_order.flush(11.0);
  shuffled.flush(11.0);
  EXPECT_EQ(shuffled.counters("gps").stale, 0);
  EXPECT_EQ(shuffled.counters("gyro").stale, 0);
  EXPECT_LT((in_order.estimate().pose - shuffled.estimate().pose).norm(), 1e-9);
  // Older than the filter history (0.3 s behind what was processed): stale, dropped.
  shuffled.addGyro(9.5, 0.0);
  EXPECT_EQ(shuffled.counters("gyro").stale, 1);
}

// A loaded machine delivers a topic late (the demo at 4x real time on 2 cores: scans and
// fixes 50-300 ms behind the gyro). Late inputs are re-filtered from the history: the
// estimate, the residual tests and the supervisor's decisions are those of the same inputs in
// stamp order -- here through a 2 m GPS step, excluded and re-included in both.
TEST(Localiser, LateInputsAreRefilteredToTheDecisionsOfTheInOrderRun) {
  for (const double delay : {0.03, 0.25, 0.9}) {  // < time_jump_reset (1 s here)
    LocaliserConfig c = config();
    c.reorder_delay = 0.0;
    c.max_reorder_delay = 0.0;  // no adaptive delay: every fix is re-filtered
    c.max_replay = 2.0;
    Localiser in_order(theMap(), c), late(theMap(), c);
    Drive d1, d2;
    d2.gps_delay = delay;
    for (Drive* d : {&d1, &d2})
      d->gps_offset = [](double t) {
        return t >= 30.0 && t < 38.0 ? Eigen::Vector2d(2.0, 0.0) : Eigen::Vector2d(0.0, 0.0);
      };
    for (Localiser* l : {&in_order, &late}) l->setSemanticState(0.0, "open_field");
    d1.run(in_order, 60.0);
    d2.run(late, 60.0);
    d2.drain(late);  // the fixes still on their way
    late.flush(60.0);
    SCOPED_TRACE("GPS delivered " + std::to_string(delay) + " s late");
    EXPECT_EQ(late.counters("gps").stale, 0);
    EXPECT_GT(late.counters("gps").late, 500);  // every fix, in fact, but the first ones
    EXPECT_GT(late.refilterings(), 500);
    EXPECT_NEAR(late.counters("gps").max_lateness, delay, 0.011);
    EXPECT_EQ(late.counters("gps").fused, in_order.counters("gps").fused);
    EXPECT_LT((in_order.estimate().pose - late.estimate().pose).norm(), 1e-9);
    const auto& h1 = in_order.supervisor().history();
    const auto& h2 = late.supervisor().history();
    ASSERT_EQ(h1.size(), h2.size());
    ASSERT_GE(h1.size(), 2u) << "the step is excluded and re-included";
    for (std::size_t k = 0; k < h1.size(); ++k) {
      EXPECT_EQ(h1[k].from, h2[k].from);
      EXPECT_EQ(h1[k].to, h2[k].to);
      EXPECT_DOUBLE_EQ(h1[k].time, h2[k].time);
    }
  }
}

TEST(Localiser, TimeJumpBackResetsAndReinitialises) {
  Localiser loc(theMap(), config());
  loc.setSemanticState(0.0, "open_field");
  Drive d;
  d.run(loc, 15.0);
  ASSERT_TRUE(loc.initialised());
  // A straggler from before a stall (back by 14 s, then current inputs again): stale.
  loc.addGyro(1.0, 0.0);
  d.run(loc, 15.5);
  EXPECT_TRUE(loc.initialised());
  EXPECT_EQ(loc.resets(), 0);
  EXPECT_EQ(loc.counters("gyro").stale, 1);
  // Bag loop: back by 14 s > time_jump_reset, and the inputs stay there.
  for (int k = 0; k < 20; ++k) loc.addGyro(1.0 + 0.01 * k, 0.0);
  EXPECT_EQ(loc.resets(), 1);
  EXPECT_FALSE(loc.initialised());
  Drive d2;
  d2.t = 1.2;
  loc.setSemanticState(1.2, "open_field");
  d2.run(loc, 20.0);
  EXPECT_TRUE(loc.initialised());
  EXPECT_LT(d2.posError(loc), 0.03);
}

// Cross-file validation at start-up: a sensor of the automaton that is no input of the
// localiser, or that no residual or data check can find faulty, is an error naming the
// supervisor file, the field and the sensor -- it would otherwise be trusted for ever.
TEST(LocaliserConfig, EverySupervisedSensorIsAnInputThatCanBeExcluded) {
  auto read = [](const std::string& path) {
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  auto write = [](const std::string& name, const std::string& text) {
    const std::string path = testing::TempDir() + name;
    std::ofstream(path) << text;
    return path;
  };
  auto replaced = [](std::string text, const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return text;
  };
  auto expectError = [](const LocaliserConfig& c, const std::string& field,
                        const std::string& reason) {
    try {
      Localiser l(theMap(), c);
      ADD_FAILURE() << "accepted " << field;
    } catch (const orchard_common::DataFileError& e) {
      EXPECT_EQ(e.file(), c.supervisor_file);
      EXPECT_EQ(e.field(), field);
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
    }
  };
  const std::string sup = read(kConfig + "/localisation_supervisor.yaml");
  LocaliserConfig c = config();
  c.supervisor_file =
      write("stereo_supervisor.yaml",
            replaced(sup, "  laser_rows: {hold_time: 3.0}\n",
                     "  laser_rows: {hold_time: 3.0}\n  stereo: {hold_time: 3.0}\n"));
  expectError(c, "sensors.stereo", "not an input of the localiser");
  // Steering out of every signature (a design fault too small to move turn_gyro_steering,
  // no row_innovation, whose signature is structural) and without a data check.
  std::string res = read(kConfig + "/residuals.yaml");
  res = replaced(res, "    steering: {offset: 0.02}\n", "    steering: {offset: 0.0001}\n");
  res = res.substr(0, res.find("  - name: row_innovation"));
  res = replaced(res, "steering: 0.2, ", "");
  c = config();
  c.residuals_file = write("blind_residuals.yaml", res);
  expectError(c, "sensors.steering", "could never be excluded");
  // The semantic states are the semantic level's: a misspelt one in the automaton (the
  // observer's end_of_row would be ignored) and one missing from the constraint model.
  c = config();
  c.supervisor_file = write(
      "misspelt_supervisor.yaml",
      replaced(sup, "  end_of_row: {unavailable: []}\n", "  end_of_rows: {unavailable: []}\n"));
  expectError(c, "semantic_states", "missing: a state the semantic level publishes");
  c.supervisor_file =
      write("extra_supervisor.yaml",
            replaced(sup, "  end_of_row: {unavailable: []}\n",
                     "  end_of_row: {unavailable: []}\n  yard: {unavailable: []}\n"));
  expectError(c, "semantic_states.yard", "not a state of the semantic level");
  c = config();
  c.constraint_model_file = write(
      "four_states_model.yaml",
      replaced(read(kConfig + "/tractor_model.yaml"),
               "semantic_states: [open_field, headland, dense_trees, sparse_trees, end_of_row]",
               "semantic_states: [open_field, headland, dense_trees, sparse_trees]"));
  try {
    Localiser l(theMap(), c);
    ADD_FAILURE() << "accepted a constraint model without end_of_row";
  } catch (const orchard_common::DataFileError& e) {
    // the residual model, which lists end_of_row for its residuals, refuses it first
    EXPECT_TRUE(e.file() == c.constraint_model_file || e.file() == c.residuals_file) << e.what();
    EXPECT_NE(e.value().find("end_of_row"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(Localiser(theMap(), config()));
}

TEST(LocaliserConfig, InvalidValuesAreRejectedNamingTheParameter) {
  LocaliserConfig c = config();
  c.reorder_delay = -1.0;
  try {
    Localiser l(theMap(), c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("reorder_delay"), std::string::npos);
  }
  for (const char* name : {"gps_bias_share", "gps_white_adapt_fixes", "gps_white_sigma_floor"}) {
    LocaliserConfig b = config();
    if (std::string(name) == "gps_bias_share") b.gps_bias_share = 1.5;
    if (std::string(name) == "gps_white_adapt_fixes") b.gps_white_adapt_fixes = NAN;
    if (std::string(name) == "gps_white_sigma_floor") b.gps_white_sigma_floor = 0.0;
    try {
      Localiser l(theMap(), b);
      ADD_FAILURE() << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(fusionVariantFromString("gated"), FusionVariant::kGated);
  EXPECT_THROW(fusionVariantFromString("kalman"), std::invalid_argument);
}

// The processing delay follows the measured lateness: fixes that keep coming 0.25 s late are
// re-filtered only until the delay (1.25 x 0.25 s) covers them, then merely reordered; the
// pose is still given at the newest input's stamp (extrapolated), on the truth. A machine
// that falls further behind than max_replay loses the too-late inputs as stale, counted.
TEST(Localiser, TheProcessingDelayFollowsTheLatenessAndThePoseStaysCurrent) {
  LocaliserConfig c = config();
  c.reorder_delay = 0.0;
  c.max_replay = 0.5;
  Localiser loc(theMap(), c);
  loc.setSemanticState(0.0, "open_field");
  Drive d;
  d.gps_delay = 0.25;
  d.flush = false;  // as the nodelet: the localiser decides how far to process
  d.run(loc, 30.0);
  const long late = loc.counters("gps").late;
  EXPECT_GT(late, 0);
  EXPECT_LT(late, 20) << "only until the delay has grown";
  const auto e = loc.estimate();
  EXPECT_NEAR(e.processing_delay, 1.25 * 0.25, 0.01);
  EXPECT_NEAR(e.stamp, d.t, 1e-9) << "given at the newest input";
  EXPECT_LT(e.filter_stamp, d.t - 0.25);
  EXPECT_LT(d.posError(loc), 0.02) << "extrapolated to the newest stamp, on the truth";
  EXPECT_EQ(loc.counters("gps").stale, 0);
  // 0.9 s behind (a machine that cannot keep up): beyond max_replay (0.5 s), stale.
  loc.addGps(d.t - 0.9, d.antenna(), 1e-4 * Eigen::Matrix2d::Identity(), 4);
  EXPECT_EQ(loc.counters("gps").stale, 1);
}

// A stalled odometry stream (a loaded machine: the gyro's messages of 1.5 s arrive in one
// burst) holds the processing instead of being taken for a silent gyro; one that stays away
// is a silent gyro, excluded max_wait (2 s) + its data timeout after it fell silent.
TEST(Localiser, AStalledStreamHoldsTheProcessingASilentOneIsExcluded) {
  for (const bool silent : {false, true}) {
    SCOPED_TRACE(silent ? "silent gyro" : "stalled gyro");
    LocaliserConfig c = config();
    c.reorder_delay = 0.05;
    Localiser loc(theMap(), c);
    loc.setSemanticState(0.0, "open_field");
    Drive d;
    d.flush = false;
    d.w = 0.02;
    d.hold_from = 20.0;
    d.hold_to = silent ? 1e9 : 21.5;
    const auto& sup = loc.supervisor();
    const std::size_t gyro = *sup.model().sensorIndex("gyro");
    double excluded_at = -1.0;
    d.run(loc, 30.0, [&] {
      if (excluded_at < 0.0 && !sup.validity()[gyro]) excluded_at = d.t;
    });
    if (silent) {
      EXPECT_GT(excluded_at, 20.0 + c.max_wait);
      EXPECT_LT(excluded_at, 20.0 + c.max_wait + 0.2 + 0.3);  // + data timeout, + delay
    } else {
      EXPECT_LT(excluded_at, 0.0) << "excluded at " << excluded_at;
      EXPECT_EQ(loc.counters("gyro").stale, 0);
      EXPECT_LT(d.posError(loc), 0.05);
    }
  }
}

// A gyro bias while the tractor stands (halted for an obstacle): nothing turns, the wheel
// difference is exactly 0, and the bias would turn the estimate's heading (0.015 rad/s: 17 deg
// in 20 s) if the gyro stayed in the prediction. The gyro-vs-wheels residual samples at
// standstill too: the gyro is excluded within its 0.5 s windows and the CUSUM's few samples,
// and the heading stays.
TEST(Localiser, AGyroBiasAtStandstillIsDetected) {
  Localiser loc(theMap(), config());
  loc.setSemanticState(0.0, "headland");
  Drive d;
  d.v = 0.0;
  d.gyro_fault = [](double t) { return t >= 10.0 ? 0.015 : 0.0; };
  initialiseConfidently(loc, d, 0.0);
  const auto& sup = loc.supervisor();
  const std::size_t gyro = *sup.model().sensorIndex("gyro");
  double excluded_at = -1.0;
  d.run(loc, 30.0, [&] {
    if (excluded_at < 0.0 && !sup.validity()[gyro]) excluded_at = d.t;
  });
  EXPECT_GT(excluded_at, 10.0);
  EXPECT_LT(excluded_at, 12.0);
  EXPECT_LT(d.headingError(loc), 0.02);  // 1.1 deg; not excluded: 0.3 rad
}

// An excluded sensor is never an input of the prediction (or of an update): once the faulty
// sensor is excluded, what it then outputs -- two different garbage streams in two twin runs --
// changes nothing in the estimate, and the motion model in use names a model without it.
TEST(Localiser, AnExcludedSensorIsNeverAnInputOfThePrediction) {
  for (const std::string faulty : {"gyro", "steering", "encoder"}) {
    SCOPED_TRACE(faulty);
    std::vector<Eigen::Vector3d> poses;
    std::set<std::string> models;
    for (const double garbage : {1.0, -1.7}) {
      Localiser loc(theMap(), config());
      loc.setSemanticState(0.0, "headland");
      Drive d;
      d.w = 0.02;
      // The fault of the benchmark scenarios from 20 s (excluded within a few s), then from
      // 30 s an output that has nothing to do with the motion.
      auto fault = [garbage](double t, double size, double none) {
        return t < 20.0 ? none : t < 30.0 ? none + size : none + size + garbage;
      };
      if (faulty == "gyro") d.gyro_fault = [=](double t) { return fault(t, 0.015, 0.0); };
      if (faulty == "steering")
        d.steering_fault = [=](double t) { return 0.3 * fault(t, 0.04 / 0.3, 0.0); };
      if (faulty == "encoder")
        d.encoder_fault = [=](double t) {
          return fault(t, 0.05, 1.0) > 0.0 ? fault(t, 0.05, 1.0) : 0.5;
        };
      const auto& sup = loc.supervisor();
      const std::size_t col = *sup.model().sensorIndex(faulty);
      bool excluded_throughout = true;
      d.run(loc, 45.0, [&] {
        if (d.t >= 29.0) {
          excluded_throughout = excluded_throughout && !sup.validity()[col];
          models.insert(loc.estimate().motion_model);
        }
      });
      EXPECT_TRUE(excluded_throughout) << "the faulty " << faulty << " is excluded by 29 s";
      poses.push_back(loc.estimate().pose);
      EXPECT_LT(d.posError(loc), 0.1);
    }
    EXPECT_LT((poses[0] - poses[1]).norm(), 1e-9) << "the excluded sensor's output was read";
    for (const std::string& m : models) {
      const auto& mm = SupervisorModel::loadFile(kConfig + "/localisation_supervisor.yaml");
      const auto it = std::find_if(mm.motionModels().begin(), mm.motionModels().end(),
                                   [&](const MotionModel& x) { return x.name == m; });
      ASSERT_NE(it, mm.motionModels().end()) << m;
      EXPECT_NE(it->speed, faulty) << m;
      EXPECT_NE(it->turn, faulty) << m;
    }
  }
}

// A gyro bias that starts in a tight turn: the turn-rate residuals allow for the steering
// model's slip there and see it only once the wheels straighten, while the GPS innovation
// sees the heading drift at once, so the GPS can be excluded first. Once the gyro is out, the
// innovation's alarm is the gyro's (it reads the gyro) and the GPS's other residual agrees:
// the GPS is re-included while the bias lasts, not after the filter has drifted away.
TEST(Localiser, AGpsExcludedForAGyroFaultComesBackOnceTheGyroIsOut) {
  Localiser loc(theMap(), config());
  loc.setSemanticState(0.0, "headland");
  Drive d;
  d.v = 1.0;
  d.gyro_fault = [](double t) { return t >= 20.0 && t < 70.0 ? 0.04 : 0.0; };
  const auto& sup = loc.supervisor();
  const std::size_t gps = *sup.model().sensorIndex("gps");
  const std::size_t gyro = *sup.model().sensorIndex("gyro");
  double gps_out = -1.0, gyro_out = -1.0, gps_back = -1.0;
  const auto watch = [&] {
    if (!sup.validity()[gps] && gps_out < 0) gps_out = d.t;
    if (!sup.validity()[gyro] && gyro_out < 0) gyro_out = d.t;
    if (gps_out >= 0 && gps_back < 0 && sup.validity()[gps]) gps_back = d.t;
  };
  d.w = 0.0;
  d.run(loc, 18.0, watch);
  d.w = 0.3;
  d.run(loc, 24.0, watch);
  d.w = 0.0;
  d.run(loc, 70.0, watch);
  // (Measured: GPS out at 22.1 s, gyro at 24.7 s, GPS back at 29.7 s -- the 5 s hold; with
  // the innovation counted against the GPS it stayed out and the estimate ended 7.7 m off.)
  ASSERT_GE(gps_out, 20.0);
  ASSERT_GE(gyro_out, 20.0);
  EXPECT_GT(gps_back, gyro_out);
  EXPECT_LT(gps_back, gyro_out + 10.0) << "GPS back within the hold time after the gyro is out";
  EXPECT_FALSE(sup.validity()[gyro]) << "the biased gyro stays out";
  EXPECT_TRUE(sup.validity()[gps]);
  EXPECT_LT(d.posError(loc), 0.1);
}
