// Odometry instruments: encoder counts and their quantisation, encoder scale / freeze /
// dropout faults, gyro noise, bias and bias random walk statistics, gyro and steering faults.
// Statistical tolerances are 4 sigma of the estimator over the given sample count.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "orchard_sim/sensors.hpp"

using orchard_sim::EncoderData;
using orchard_sim::FaultSpec;
using orchard_sim::GyroData;
using orchard_sim::OdometryParams;
using orchard_sim::OdometrySensors;
using orchard_sim::Scenario;
using orchard_sim::SteeringData;
using orchard_sim::TractorState;

namespace {

constexpr double kRadius = 0.42;  // m, rear wheel (TractorParams default)

/// Straight drive at `speed` (negative: reversing): both rear wheels turn by s / r.
TractorState drive(double t, double speed) {
  TractorState s;
  s.t = t;
  s.speed = speed;
  s.x = speed * t;
  s.left_wheel_angle = s.right_wheel_angle = speed * t / kRadius;
  return s;
}

double exactCounts(double wheel_angle, int cpr) { return wheel_angle / (2.0 * M_PI) * cpr; }

Scenario withFault(const std::string& sensor, const std::string& type, double start,
                   double duration, std::vector<double> magnitude = {}) {
  Scenario s;
  FaultSpec f;
  f.sensor = sensor;
  f.type = type;
  f.start = start;
  f.duration = duration;
  f.magnitude = std::move(magnitude);
  s.faults.push_back(f);
  return s;
}

struct Moments {
  double mean = 0.0, sd = 0.0;
  int n = 0;
};

Moments moments(const std::vector<double>& v) {
  Moments m;
  m.n = static_cast<int>(v.size());
  for (double x : v) m.mean += x;
  m.mean /= m.n;
  for (double x : v) m.sd += (x - m.mean) * (x - m.mean);
  m.sd = std::sqrt(m.sd / (m.n - 1));
  return m;
}

}  // namespace

TEST(OdometrySensors, EncoderCountsAreTheDistanceInWheelTurnsQuantised) {
  const OdometryParams p;
  for (double speed : {2.0, -0.7}) {
    OdometrySensors odo(p, 1);
    const Scenario none;
    for (int k = 0; k <= 3000; ++k) {  // 60 s at 50 Hz
      const TractorState truth = drive(k / p.encoder_rate, speed);
      EncoderData e{};
      ASSERT_TRUE(odo.encoders(truth, none, e));
      // counts = distance / (2 pi r) * counts_per_rev, rounded: within half a count.
      const double expected = exactCounts(speed * truth.t / kRadius, p.encoder_counts_per_rev);
      EXPECT_LE(std::abs(e.left - expected), 0.5 + 1e-9) << truth.t;
      EXPECT_LE(std::abs(e.right - expected), 0.5 + 1e-9) << truth.t;
      EXPECT_DOUBLE_EQ(e.stamp, truth.t);
    }
  }
  // 120 m forward = 120 / (2 pi 0.42) turns = 45.47 turns = 93128.3 counts.
  OdometrySensors odo(p, 1);
  EncoderData e{};
  odo.encoders(drive(60.0, 2.0), Scenario{}, e);
  EXPECT_EQ(e.left, 93128);
}

TEST(OdometrySensors, EncoderScaleFaultMultipliesTheCountRateWithoutAJump) {
  const OdometryParams p;
  OdometrySensors odo(p, 2);
  const Scenario s = withFault("encoder", "scale", 10.0, 10.0, {1.05});
  std::vector<EncoderData> e;
  for (int k = 0; k <= 1500; ++k) {  // 30 s at 50 Hz, 2 m/s
    EncoderData d{};
    ASSERT_TRUE(odo.encoders(drive(k / p.encoder_rate, 2.0), s, d));
    e.push_back(d);
  }
  // 1552.1 counts/s at 2 m/s, one 20 ms step 31.04 counts. A rate over a span has +-0.5
  // count of rounding at both ends: tolerance 1 count / span.
  const double per_s = exactCounts(2.0 / kRadius, p.encoder_counts_per_rev);
  auto rate = [&](int k0, int k1) {
    return static_cast<double>(e[k1].left - e[k0].left) / ((k1 - k0) / p.encoder_rate);
  };
  EXPECT_NEAR(rate(0, 499), per_s, 1.0 / 9.98);           // before: nominal
  EXPECT_NEAR(rate(501, 999), 1.05 * per_s, 1.0 / 9.96);  // inside: 1.05 x
  EXPECT_NEAR(rate(1000, 1500), per_s, 1.0 / 10.0);       // after: nominal again
  // No jump at the start: the step into the window is at most 1.05 x a nominal step.
  const double step = per_s / p.encoder_rate;
  EXPECT_LE(e[500].left - e[499].left, 1.05 * step + 1.0);
  EXPECT_GE(e[500].left - e[499].left, step - 1.0);
  // The extra 5 % of the 10 s in the window (500 steps) stays in the counts afterwards.
  EXPECT_NEAR(e[1500].left - exactCounts(60.0 / kRadius, p.encoder_counts_per_rev),
              0.05 * 10.0 * per_s, 0.5 + 1e-6);
  EXPECT_EQ(e[1500].left, e[1500].right);
}

TEST(OdometrySensors, EncoderFreezeSticksTheCountsThenCountingResumes) {
  const OdometryParams p;
  OdometrySensors odo(p, 3);
  const Scenario s = withFault("encoder", "freeze", 4.0, 2.0);
  std::vector<EncoderData> e;
  for (int k = 0; k <= 500; ++k) {
    EncoderData d{};
    ASSERT_TRUE(odo.encoders(drive(k / p.encoder_rate, 1.5), s, d));
    e.push_back(d);
  }
  for (int k = 200; k < 300; ++k) EXPECT_EQ(e[k].left, e[199].left) << k;
  // After the freeze the counts grow at the normal rate from the stuck value (the counts
  // of the frozen 2 s are lost), without a jump to the true value.
  const double step = exactCounts(1.5 / p.encoder_rate / kRadius, p.encoder_counts_per_rev);
  EXPECT_NEAR(e[300].left - e[299].left, step, 1.0);
  const double lost = exactCounts(1.5 * 2.0 / kRadius, p.encoder_counts_per_rev);
  EXPECT_NEAR(exactCounts(1.5 * 10.0 / kRadius, p.encoder_counts_per_rev) - e[500].left, lost,
              0.5 + 1e-6);
}

TEST(OdometrySensors, EncoderDropoutPublishesNothingExactlyInTheWindow) {
  const OdometryParams p;
  OdometrySensors odo(p, 4);
  const Scenario s = withFault("encoder", "dropout", 2.5, 1.0);
  for (int k = 0; k <= 250; ++k) {
    const TractorState truth = drive(k / p.encoder_rate, 1.0);
    EncoderData d{};
    const bool published = odo.encoders(truth, s, d);
    EXPECT_EQ(published, !(truth.t >= 2.5 && truth.t < 2.5 + 1.0)) << truth.t;
    if (published) {  // the counter kept counting: the true counts again after the window
      EXPECT_LE(std::abs(d.left - exactCounts(truth.t / kRadius, p.encoder_counts_per_rev)),
                0.5 + 1e-9);
    }
  }
}

TEST(OdometrySensors, GyroNoiseAndBiasMatchTheParameters) {
  OdometryParams p;
  p.gyro_bias_walk = 0.0;  // the walk is tested on its own below
  OdometrySensors odo(p, 5);
  const Scenario none;
  std::vector<double> err;
  const double true_rate = 0.2;
  for (int k = 0; k < 20000; ++k) {  // 200 s at 100 Hz
    TractorState truth;
    truth.t = k / p.gyro_rate;
    truth.yaw_rate = true_rate;
    GyroData g{};
    ASSERT_TRUE(odo.gyro(truth, none, g));
    EXPECT_DOUBLE_EQ(g.stamp, truth.t);
    err.push_back(g.yaw_rate - true_rate);
  }
  const Moments m = moments(err);
  // Mean: sd sigma / sqrt(N) = 1.4e-5 rad/s; std: relative sd 1 / sqrt(2N) = 0.5 %.
  EXPECT_NEAR(m.mean, p.gyro_bias, 4.0 * p.gyro_sigma / std::sqrt(m.n));
  EXPECT_NEAR(m.sd / p.gyro_sigma, 1.0, 4.0 / std::sqrt(2.0 * m.n));
  // White: lag-1 autocorrelation sd 1 / sqrt(N).
  double num = 0, den = 0;
  for (int k = 0; k < m.n; ++k) {
    den += (err[k] - m.mean) * (err[k] - m.mean);
    if (k + 1 < m.n) num += (err[k] - m.mean) * (err[k + 1] - m.mean);
  }
  EXPECT_NEAR(num / den, 0.0, 4.0 / std::sqrt(m.n));
}

TEST(OdometrySensors, GyroBiasRandomWalkGrowsAsSqrtTime) {
  OdometryParams p;
  p.gyro_sigma = 0.0;  // isolate the walk
  p.gyro_bias = 0.0;
  OdometrySensors odo(p, 6);
  const Scenario none;
  std::vector<double> out;
  for (int k = 0; k <= 200000; ++k) {  // 2000 s at 100 Hz, stationary
    TractorState truth;
    truth.t = k / p.gyro_rate;
    GyroData g{};
    odo.gyro(truth, none, g);
    out.push_back(g.yaw_rate);
  }
  // Non-overlapping 1 s increments of the walk: N(0, walk^2 * 1 s), 2000 independent
  // samples; sample variance relative sd sqrt(2 / N) = 3.2 %, on the std half that.
  std::vector<double> inc;
  for (int k = 100; k < static_cast<int>(out.size()); k += 100)
    inc.push_back(out[k] - out[k - 100]);
  const Moments m = moments(inc);
  EXPECT_NEAR(m.sd / p.gyro_bias_walk, 1.0, 4.0 / std::sqrt(2.0 * m.n));
  EXPECT_NEAR(m.mean, 0.0, 4.0 * p.gyro_bias_walk / std::sqrt(m.n));
  // Repeating a call at the same time does not advance the walk.
  TractorState truth;
  truth.t = 2000.0;
  GyroData g{};
  odo.gyro(truth, none, g);
  EXPECT_DOUBLE_EQ(g.yaw_rate, out.back());
}

TEST(OdometrySensors, GyroFaultsBiasScaleFreezeDropout) {
  const OdometryParams p;
  const double true_rate = 0.3;
  auto run = [&](const Scenario& s, std::vector<GyroData>& out, std::vector<bool>& pub) {
    OdometrySensors odo(p, 7);  // same seed: same noise as the fault-free run
    for (int k = 0; k < 1000; ++k) {
      TractorState truth;
      truth.t = k / p.gyro_rate;
      truth.yaw_rate = true_rate;
      GyroData g{};
      pub.push_back(odo.gyro(truth, s, g));
      out.push_back(g);
    }
  };
  std::vector<GyroData> clean, bias, scale, freeze, drop;
  std::vector<bool> pc, pb, ps, pf, pd;
  run(Scenario{}, clean, pc);
  run(withFault("gyro", "bias", 3.0, 2.0, {0.02}), bias, pb);
  run(withFault("gyro", "scale", 3.0, 2.0, {1.1}), scale, ps);
  run(withFault("gyro", "freeze", 3.0, 2.0), freeze, pf);
  run(withFault("gyro", "dropout", 3.0, 2.0), drop, pd);
  for (int k = 0; k < 1000; ++k) {
    const bool in = k >= 300 && k < 500;
    EXPECT_TRUE(pc[k] && pb[k] && ps[k] && pf[k]);
    EXPECT_NEAR(bias[k].yaw_rate - clean[k].yaw_rate, in ? 0.02 : 0.0, 1e-12) << k;
    EXPECT_NEAR(scale[k].yaw_rate - clean[k].yaw_rate, in ? 0.1 * true_rate : 0.0, 1e-12) << k;
    EXPECT_DOUBLE_EQ(freeze[k].yaw_rate, in ? clean[299].yaw_rate : clean[k].yaw_rate) << k;
    EXPECT_EQ(pd[k], !in) << k;
    EXPECT_EQ(drop[k].valid, !in);
    if (!in) EXPECT_DOUBLE_EQ(drop[k].yaw_rate, clean[k].yaw_rate) << k;
  }
}

TEST(OdometrySensors, SteeringIsTruthPlusOffsetAndNoiseQuantised) {
  OdometryParams p;
  p.steering_offset = 0.01;
  OdometrySensors odo(p, 8);
  const Scenario none;
  std::vector<double> err;
  for (int k = 0; k < 10000; ++k) {
    TractorState truth;
    truth.t = k / p.steering_rate;
    truth.steering_angle = 0.2 * std::sin(0.1 * truth.t);
    SteeringData st{};
    ASSERT_TRUE(odo.steering(truth, none, st));
    EXPECT_TRUE(st.valid);
    EXPECT_NEAR(st.angle * 1000.0, std::round(st.angle * 1000.0), 1e-6);  // 0.001 rad steps
    err.push_back(st.angle - truth.steering_angle);
  }
  const Moments m = moments(err);
  // Gaussian sigma plus uniform quantisation (q^2 / 12): sd sqrt(0.003^2 + 1e-6 / 12).
  const double sd = std::sqrt(p.steering_sigma * p.steering_sigma + 1e-6 / 12.0);
  EXPECT_NEAR(m.mean, p.steering_offset, 4.0 * sd / std::sqrt(m.n));
  EXPECT_NEAR(m.sd / sd, 1.0, 4.0 / std::sqrt(2.0 * m.n));
}

TEST(OdometrySensors, SteeringFaultsOffsetFreezeDropout) {
  const OdometryParams p;
  auto run = [&](const Scenario& s, std::vector<SteeringData>& out, std::vector<bool>& pub) {
    OdometrySensors odo(p, 9);
    for (int k = 0; k < 500; ++k) {
      TractorState truth;
      truth.t = k / p.steering_rate;
      truth.steering_angle = 0.3 * std::sin(0.5 * truth.t);
      SteeringData st{};
      pub.push_back(odo.steering(truth, s, st));
      out.push_back(st);
    }
  };
  std::vector<SteeringData> clean, offset, freeze, drop;
  std::vector<bool> pc, po, pf, pd;
  run(Scenario{}, clean, pc);
  run(withFault("steering", "offset", 2.0, 4.0, {0.05}), offset, po);
  run(withFault("steering", "freeze", 2.0, 4.0), freeze, pf);
  run(withFault("steering", "dropout", 2.0, 4.0), drop, pd);
  for (int k = 0; k < 500; ++k) {
    const bool in = k >= 100 && k < 300;
    EXPECT_TRUE(pc[k] && po[k] && pf[k]);
    // The offset is a whole number of quanta: exact up to rounding of the sum.
    EXPECT_NEAR(offset[k].angle - clean[k].angle, in ? 0.05 : 0.0, 1e-9) << k;
    EXPECT_DOUBLE_EQ(freeze[k].angle, in ? clean[99].angle : clean[k].angle) << k;
    EXPECT_EQ(pd[k], !in) << k;
    EXPECT_EQ(drop[k].valid, !in) << k;
  }
}
