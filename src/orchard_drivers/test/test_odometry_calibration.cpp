// Odometry calibration on synthetic drives with known encoder scale 1.03, steering offset
// 0.02 rad and gyro bias 0.004 rad/s and realistic noise (the simulator's instruments:
// gyro 0.002 rad/s white, steering 0.003 rad + 0.001 rad quantisation, RTK-GPS 0.02 m
// Gauss-Markov with 20 s correlation time, 10 Hz, antenna 0.3 m ahead of the rear axle).
// Tolerances are derived from these noises and the data length in the comments of each test.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "orchard_common/data_file.hpp"
#include "orchard_drivers/odometry_calibration.hpp"

using orchard_drivers::CalibrationInput;
using orchard_drivers::CalibrationResult;
using orchard_drivers::OdometryParameters;

namespace {

constexpr double kScale = 1.03, kOffset = 0.02, kBias = 0.004;

struct Segment {
  double duration, speed, steering;  // targets; speed and steering are rate-limited
};

// Bicycle model at 100 Hz (0.8 m/s^2, 0.6 rad/s steering rate) driving the segments; the
// instruments at their rates. Three 30 s straight stretches joined by a left and a right
// U-turn (R = 4.7 m), optionally starting with `still` seconds standing still.
CalibrationInput synthesize(double still, std::uint64_t seed, bool float_gap = true) {
  const OdometryParameters p;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double q_true = 2.0 * M_PI * p.wheel_radius / (p.counts_per_rev * kScale);
  const double turn = 0.39;  // rad: R = L / tan = 4.7 m
  std::vector<Segment> segs = {{still, 0.0, 0.0}, {30.0, 1.5, 0.0},   {10.5, 1.5, turn},
                               {30.0, 1.5, 0.0},  {10.5, 1.5, -turn}, {30.0, 1.5, 0.0},
                               {3.0, 0.0, 0.0}};
  CalibrationInput in;
  in.lever_arm = {0.3, 0.0};
  double x = 10.0, y = -5.0, yaw = 0.3, v = 0.0, delta = 0.0, wl = 0.0, wr = 0.0, t = 0.0;
  const double dt = 0.01;
  Eigen::Vector2d gm(n01(rng), n01(rng));  // unit Gauss-Markov GPS error
  const double rho = std::exp(-0.1 / 20.0);
  long step = 0;
  for (const auto& s : segs) {
    const long n = std::lround(s.duration / dt);
    for (long i = 0; i < n; ++i, ++step) {
      delta += std::clamp(s.steering - delta, -0.6 * dt, 0.6 * dt);
      v += std::clamp(s.speed - v, -0.8 * dt, 0.8 * dt);
      const double w = v * std::tan(delta) / p.wheelbase;
      if (std::abs(w) > 1e-12) {
        x += v / w * (std::sin(yaw + w * dt) - std::sin(yaw));
        y += v / w * (std::cos(yaw) - std::cos(yaw + w * dt));
      } else {
        x += v * dt * std::cos(yaw);
        y += v * dt * std::sin(yaw);
      }
      yaw += w * dt;
      wl += (v - w * p.track_width / 2.0) * dt;
      wr += (v + w * p.track_width / 2.0) * dt;
      t += dt;
      in.gyro.push_back({t, w + kBias + 0.002 * n01(rng)});
      if (step % 2 == 0) {
        in.encoders.push_back({t, std::llround(wl / q_true), std::llround(wr / q_true)});
        const double meas = delta + kOffset + 0.003 * n01(rng);
        in.steering.push_back({t, std::round(meas / 0.001) * 0.001});
      }
      if (step % 10 == 0) {
        gm = rho * gm + std::sqrt(1.0 - rho * rho) * Eigen::Vector2d(n01(rng), n01(rng));
        // A stretch of RTK float (quality 5, 0.25 m errors) that must not be used.
        const bool is_float = float_gap && t > still + 40.0 && t < still + 45.0;
        const double sigma = is_float ? 0.25 : 0.02;
        const double ax = x + 0.3 * std::cos(yaw), ay = y + 0.3 * std::sin(yaw);
        in.gps.push_back({t, ax + sigma * gm.x() + (is_float ? 0.5 : 0.0), ay + sigma * gm.y(),
                          is_float ? 5 : 4});
      }
    }
  }
  return in;
}

void print(const CalibrationResult& r) {
  std::printf("scale %.5f +- %.5f, offset %.5f +- %.5f (gps %.5f +- %.5f), bias %.5f +- %.5f\n",
              r.encoder_scale.value, r.encoder_scale.std_error, r.steering_offset.value,
              r.steering_offset.std_error, r.steering_offset_gps.value,
              r.steering_offset_gps.std_error, r.gyro_bias.value, r.gyro_bias.std_error);
}

}  // namespace

// Tolerances (1 sigma, then 4 sigma asserted; the 1-sigma figures were also checked
// empirically over 20 seeds):
// - scale: per 1 s window the chord errs by the GPS error difference over 1 s (0.02 m with
//   20 s correlation: 0.02 sqrt(2 (1 - e^-0.05)) = 0.0063 m), relative to 1.5 m: 0.0042;
//   over ~84 straight windows: 4.6e-4 (empirically 4.8e-4); the encoder quantisation
//   (1.3 mm per window, not accumulating) is smaller -> 4 sigma = 0.002.
// - bias, standing still 5 s: 0.002 / sqrt(500) = 9e-5 -> 4 sigma = 4e-4.
// - offset: d_offset = d_bias * L / v = 1.27 * 9e-5 = 1.1e-4, plus steering noise
//   0.003 / sqrt(4500 samples) = 4.5e-5 and gyro noise 0.002 * 1.27 / sqrt(9000) = 3e-5
//   -> 1.3e-4, 4 sigma = 5e-4.
TEST(OdometryCalibration, RecoversScaleOffsetAndBiasWithAStandstill) {
  const auto in = synthesize(5.0, 11);
  const CalibrationResult r = orchard_drivers::calibrateOdometry(in, OdometryParameters{});
  print(r);
  EXPECT_NEAR(r.encoder_scale.value, kScale, 0.002);
  EXPECT_NEAR(r.gyro_bias.value, kBias, 4e-4);
  EXPECT_NEAR(r.steering_offset.value, kOffset, 5e-4);
  EXPECT_EQ(r.gyro_bias.method, "mean gyro while standing still");
  // The standard errors are consistent with the noise (not zero, not huge).
  EXPECT_GT(r.gyro_bias.std_error, 5e-5);
  EXPECT_LT(r.gyro_bias.std_error, 2e-4);
  EXPECT_GT(r.encoder_scale.std_error, 0.0);
  EXPECT_LT(r.encoder_scale.std_error, 0.002);
  EXPECT_LT(r.steering_offset.std_error, 5e-4);
  // RTK float fixes are not used: 5 s of them at 10 Hz.
  EXPECT_NEAR(static_cast<double>(r.other_fixes), 50.0, 1.0);
  // Three straight stretches of ~28 s (the turns and their neighbouring windows excluded).
  EXPECT_GT(r.straight_windows, 60);
  EXPECT_LT(r.straight_windows, 95);
  // Whole run (turns included, no slip in this model): the same scale.
  EXPECT_NEAR(r.scale_whole_run, kScale, 0.003);
  EXPECT_DOUBLE_EQ(r.params.encoder_scale, r.encoder_scale.value);
  // The GPS cross-check of the offset: per pair of windows the GPS yaw rate errs by
  // 0.0042 rad * sqrt(2) / 1 s = 0.006 rad/s (see below), times L / v = 1.27 -> 0.0076 rad
  // per row, over ~80 rows -> 8.5e-4 (less: consecutive pairs telescope) -> 4 sigma 0.0035.
  EXPECT_GT(r.steering_offset_gps.samples, 60);
  EXPECT_NEAR(r.steering_offset_gps.value, kOffset, 0.0035);
  EXPECT_LT(r.steering_offset_gps.std_error, 0.003);
}

// Never standing still: the bias from gyro - GPS yaw rate on the straight stretches. The
// chord directions at the two ends of a ~28 s stretch err by 0.0063 m / 1.5 m = 0.0042 rad
// each (GPS error difference over 1 s, see above) -> 0.006 rad / 28 s = 2.1e-4 rad/s per
// stretch, / sqrt(3) = 1.2e-4 (empirically 1.6e-4: the pairs next to the turns are noisier)
// -> 4 sigma = 6.5e-4. The offset then errs by L / v = 1.27 times that: 4 sigma = 8.5e-4.
TEST(OdometryCalibration, RecoversTheBiasFromGpsWhenNeverStandingStill) {
  const auto in = synthesize(0.0, 12);
  const CalibrationResult r = orchard_drivers::calibrateOdometry(in, OdometryParameters{});
  print(r);
  EXPECT_EQ(r.gyro_bias.method, "gyro - RTK-GPS yaw rate on straight stretches");
  EXPECT_NEAR(r.gyro_bias.value, kBias, 6.5e-4);
  EXPECT_NEAR(r.steering_offset.value, kOffset, 8.5e-4);
  EXPECT_NEAR(r.encoder_scale.value, kScale, 0.002);
}

TEST(OdometryCalibration, LeverArmMatters) {
  // Without the lever arm the antenna track is used as the rear-axle track: in the turns
  // it is the wrong radius, on straights it does not matter -- the scale stays right, the
  // result is still within tolerance; a wrong lever arm sideways (1 m) biases nothing on
  // straights either. What must hold: the estimate does not depend on it beyond the noise.
  auto in = synthesize(5.0, 13);
  const auto a = orchard_drivers::calibrateOdometry(in, OdometryParameters{});
  in.lever_arm = {0.0, 0.0};
  const auto b = orchard_drivers::calibrateOdometry(in, OdometryParameters{});
  EXPECT_NEAR(a.encoder_scale.value, b.encoder_scale.value, 5e-4);
  // The whole-run ratio sees the turns: the antenna (0.3 m ahead) runs on a larger circle
  // (sqrt(4.7^2 + 0.3^2) = 4.71 m), so its track is longer and the ratio smaller.
  EXPECT_LT(b.scale_whole_run, a.scale_whole_run);
}

TEST(OdometryCalibration, ClearErrorsOnInsufficientData) {
  auto in = synthesize(5.0, 14, false);
  for (auto& g : in.gps) g.quality = 5;  // RTK float only
  try {
    orchard_drivers::calibrateOdometry(in, OdometryParameters{});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("RTK-fixed"), std::string::npos) << e.what();
  }
  auto no_enc = synthesize(5.0, 14, false);
  no_enc.encoders.clear();
  EXPECT_THROW(orchard_drivers::calibrateOdometry(no_enc, OdometryParameters{}),
               std::runtime_error);
}

TEST(OdometryCalibration, WrittenFileLoadsBackAsParameters) {
  const auto r = orchard_drivers::calibrateOdometry(synthesize(5.0, 15), OdometryParameters{});
  const std::string text = orchard_drivers::formatCalibration(r, "synthetic \"drive\"");
  const auto p = orchard_drivers::parseOdometryParameters(text, "calibration.yaml");
  EXPECT_NEAR(p.encoder_scale, r.encoder_scale.value, 1e-8);
  EXPECT_NEAR(p.steering_offset, r.steering_offset.value, 1e-8);
  EXPECT_NEAR(p.gyro_bias, r.gyro_bias.value, 1e-8);
  const auto n = orchard_common::DataNode::loadString(text, "calibration.yaml");
  EXPECT_NEAR(n["calibration"]["encoder_scale"]["std_error"].asDouble(), r.encoder_scale.std_error,
              1e-9);
  EXPECT_EQ(n["calibration"]["source"].asString(), "synthetic \"drive\"");
}
