// OdometryModel: known answers for straight drives and circles (the only error left is the
// count quantisation, q = 2 pi r / N = 1.29 mm for the simulated tractor), calibration
// parameters applied, input checks, staleness fallback, covariance growth, parameter files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_common/geometry.hpp"
#include "orchard_drivers/odometry_model.hpp"

using orchard_drivers::HeadingSource;
using orchard_drivers::OdometryModel;
using orchard_drivers::OdometryParameters;
using Result = orchard_drivers::OdometryModel::EncoderResult;

namespace {

// Drives a circle (or a straight line when radius is infinite) at speed v for `duration`
// with 50 Hz encoders (counts rounded from the exact cumulative wheel distances, as a real
// quadrature counter gives them), 100 Hz gyro and 50 Hz steering, all consistent with the
// bicycle model of the parameters. `true_scale` is the encoder scale the counts have.
struct Drive {
  double v = 1.5, radius = INFINITY, duration = 10.0;
  double true_scale = 1.0, gyro_bias = 0.0, steering_offset = 0.0;
};

void drive(OdometryModel& m, const Drive& d, double t0 = 0.0) {
  const auto& p = m.params();
  const double w = std::isfinite(d.radius) ? d.v / d.radius : 0.0;
  const double steer = std::isfinite(d.radius) ? std::atan(p.wheelbase / d.radius) : 0.0;
  const double q_true = 2.0 * M_PI * p.wheel_radius / (p.counts_per_rev * d.true_scale);
  const int n = static_cast<int>(std::lround(d.duration * 100.0));
  for (int i = 0; i <= n; ++i) {
    const double t = t0 + i / 100.0;
    const double s = t - t0;
    m.addGyro(t, w + d.gyro_bias);
    if (i % 2 == 0) {
      m.addSteering(t, steer + d.steering_offset);
      const double left = (d.v - w * p.track_width / 2.0) * s / q_true;
      const double right = (d.v + w * p.track_width / 2.0) * s / q_true;
      m.addEncoders(t, std::llround(left), std::llround(right));
    }
  }
}

double quantum(const OdometryParameters& p) { return p.metresPerCount(); }

}  // namespace

TEST(OdometryModel, StraightDriveCountsGiveTheDistanceExactly) {
  OdometryParameters p;
  OdometryModel m(p);
  EXPECT_EQ(m.addEncoders(0.0, 100, 100), Result::First);
  m.addGyro(0.0, 0.0);
  for (int i = 1; i <= 200; ++i) {
    m.addGyro(0.02 * i, 0.0);
    ASSERT_EQ(m.addEncoders(0.02 * i, 100 + 10 * i, 100 + 10 * i), Result::Integrated);
  }
  // 2000 counts of 2 pi 0.42 / 2048 m: no rounding beyond double precision.
  const double expected = 2000.0 * 2.0 * M_PI * 0.42 / 2048.0;
  EXPECT_NEAR(m.state().x, expected, 1e-12);
  EXPECT_NEAR(m.state().y, 0.0, 1e-12);
  EXPECT_NEAR(m.state().yaw, 0.0, 1e-12);
  EXPECT_NEAR(m.state().distance, expected, 1e-12);
  EXPECT_NEAR(m.state().v, 10.0 * quantum(p) / 0.02, 1e-9);
  EXPECT_EQ(m.stats().steps, 200);
}

TEST(OdometryModel, CircleGivesRadiusAndHeadingForEachHeadingSource) {
  for (HeadingSource src :
       {HeadingSource::Gyro, HeadingSource::Steering, HeadingSource::EncodersDifferential}) {
    SCOPED_TRACE(orchard_drivers::toString(src));
    OdometryParameters p;
    p.heading_source = src;
    OdometryModel m(p);
    Drive d;
    d.radius = 6.0;
    d.duration = 2.0 * M_PI * d.radius / d.v / 2.0;  // about half a circle
    drive(m, d);
    // The last encoder message is at a multiple of 20 ms: the truth is the arc up to there.
    const double wt = d.v / d.radius * m.state().stamp;
    // Quantisation: the cumulative counts are rounded (<= q/2 per wheel at the end); the
    // wheel difference then gives a heading error <= q / track = 1e-3 rad, the others are
    // exact up to rounding (constant inputs: the arc integration is exact).
    const double q = quantum(p);
    // The steering model's yaw is ds tan(theta) / L: the distance error q/2 over R.
    const double yaw_tol = src == HeadingSource::EncodersDifferential ? q / p.track_width
                           : src == HeadingSource::Steering           ? q / d.radius
                                                                      : 1e-6;
    EXPECT_NEAR(orchard_common::wrapAngle(m.state().yaw - wt), 0.0, yaw_tol);
    // Position: distance error <= q/2 along the track plus R * yaw error across it.
    const double pos_tol = q + d.radius * yaw_tol + 1e-6;
    EXPECT_NEAR(m.state().x, d.radius * std::sin(wt), pos_tol);
    EXPECT_NEAR(m.state().y, d.radius * (1.0 - std::cos(wt)), pos_tol);
    // Radius of the path from the state: distance travelled / heading change.
    EXPECT_NEAR(m.state().distance / std::abs(m.state().yaw), d.radius,
                (q + d.radius * yaw_tol) / wt + 1e-9);
    EXPECT_NEAR(m.state().yaw_rate, d.v / d.radius, 2.0 * q / p.track_width / 0.02 + 1e-6);
    EXPECT_EQ(m.state().heading_used, src);
  }
}

TEST(OdometryModel, CalibrationParametersAreApplied) {
  OdometryParameters p;
  p.encoder_scale = 1.03;
  p.gyro_bias = 0.004;
  OdometryModel m(p);
  Drive d;
  d.true_scale = 1.03;  // the encoders count 3 % fast
  d.gyro_bias = 0.004;
  d.duration = 10.0;
  drive(m, d);
  EXPECT_NEAR(m.state().x, 15.0, quantum(p));  // the true 15 m, not 15.45 m
  EXPECT_NEAR(m.state().yaw, 0.0, 1e-9);       // the bias is removed
  EXPECT_NEAR(m.state().y, 0.0, 1e-9);

  // Without the calibration the same data give 3 % more distance and a drifting heading.
  OdometryModel raw(OdometryParameters{});
  drive(raw, d);
  EXPECT_NEAR(raw.state().distance, 15.45, 0.01);
  EXPECT_NEAR(raw.state().yaw, 0.04, 1e-3);

  // Steering offset: a circle of R = 8 m measured with a 0.02 rad offset.
  OdometryParameters ps;
  ps.heading_source = HeadingSource::Steering;
  ps.steering_offset = 0.02;
  OdometryModel ms(ps);
  Drive c;
  c.radius = 8.0;
  c.steering_offset = 0.02;
  c.duration = M_PI * c.radius / c.v;
  drive(ms, c);
  EXPECT_NEAR(std::abs(ms.state().yaw), M_PI, 1e-3);  // q/2 distance error / R
  EXPECT_NEAR(ms.state().y, 16.0, 0.01);
}

TEST(OdometryModel, TimeJumpBackwardsResetsTheReference) {
  OdometryModel m(OdometryParameters{});
  Drive d;
  d.duration = 2.0;
  drive(m, d, 100.0);
  const double x = m.state().x;
  ASSERT_NEAR(x, 3.0, 0.01);
  // Bag loop: time back to 0 and counts back to 0 -- no motion, no rejection.
  EXPECT_EQ(m.addEncoders(0.0, 0, 0), Result::TimeReset);
  EXPECT_EQ(m.stats().time_resets, 1);
  EXPECT_DOUBLE_EQ(m.state().x, x);
  m.addGyro(0.02, 0.0);
  EXPECT_EQ(m.addEncoders(0.02, 20, 20), Result::Integrated);
  EXPECT_NEAR(m.state().x, x + 20 * quantum(m.params()), 1e-12);
  EXPECT_EQ(m.addEncoders(0.02, 20, 20), Result::Duplicate);
  EXPECT_EQ(m.stats().rejected_jumps, 0);
}

TEST(OdometryModel, ImplausibleCountJumpsAreRejectedAndCounted) {
  OdometryParameters p;
  OdometryModel m(p);
  m.addGyro(0.0, 0.0);
  m.addEncoders(0.0, 0, 0);
  m.addGyro(0.02, 0.0);
  ASSERT_EQ(m.addEncoders(0.02, 20, 20), Result::Integrated);
  const double x = m.state().x;
  // 1e6 counts in 20 ms = 64 km/s: a glitch.
  m.addGyro(0.04, 0.0);
  EXPECT_EQ(m.addEncoders(0.04, 1000000, 40), Result::Rejected);
  EXPECT_EQ(m.stats().rejected_jumps, 1);
  EXPECT_DOUBLE_EQ(m.state().x, x);
  // The next plausible message is integrated from the last good reference.
  m.addGyro(0.06, 0.0);
  EXPECT_EQ(m.addEncoders(0.06, 60, 60), Result::Integrated);
  EXPECT_NEAR(m.state().x, 60 * quantum(p), 1e-12);
  // Just below the limit (max_wheel_speed 8 m/s + 1 count) is accepted.
  const auto limit = static_cast<std::int64_t>(std::floor(8.0 * 0.02 / quantum(p)));
  m.addGyro(0.08, 0.0);
  EXPECT_EQ(m.addEncoders(0.08, 60 + limit, 60 + limit), Result::Integrated);
  // A counter restart (driver restarted at 5000): rejected 4 times, then the new reference.
  std::int64_t c = 5000000;
  for (int i = 0; i < p.max_consecutive_rejects - 1; ++i) {
    EXPECT_EQ(m.addEncoders(0.1 + 0.02 * i, c, c), Result::Rejected);
    c += 20;
  }
  EXPECT_EQ(m.addEncoders(0.2, c, c), Result::CountReset);
  const double x_reset = m.state().x;
  m.addGyro(0.22, 0.0);
  EXPECT_EQ(m.addEncoders(0.22, c + 20, c + 20), Result::Integrated);
  EXPECT_NEAR(m.state().x - x_reset, 20 * quantum(p), 1e-12);
  EXPECT_EQ(m.stats().count_resets, 1);
}

TEST(OdometryModel, StaleGyroFallsBackToSteeringThenToTheWheels) {
  OdometryParameters p;
  OdometryModel m(p);
  const double steer = std::atan(p.wheelbase / 10.0);  // R = 10 m
  m.addEncoders(0.0, 0, 0);
  m.addGyro(0.0, 0.5);  // a wrong rate, but soon stale
  m.addSteering(0.0, steer);
  std::int64_t c = 0;
  for (int i = 1; i <= 10; ++i) {
    c += 20;
    m.addSteering(0.02 * i, steer);
    m.addEncoders(0.02 * i, c, c);
  }
  // Up to 0.1 s the last gyro sample (0.5 rad/s) is used, later steps fall back to steering.
  EXPECT_EQ(m.state().heading_used, HeadingSource::Steering);
  EXPECT_EQ(m.stats().gyro_stale_steps, 5);  // steps at 0.12 .. 0.20 s
  EXPECT_NEAR(m.state().yaw_rate, 20 * quantum(p) / 0.02 / 10.0, 1e-9);
  // Steering silent as well: the wheel difference (equal counts: straight).
  for (int i = 11; i <= 20; ++i) {
    c += 20;
    m.addEncoders(0.02 * i, c, c);
  }
  EXPECT_EQ(m.state().heading_used, HeadingSource::EncodersDifferential);
  EXPECT_NEAR(m.state().yaw_rate, 0.0, 1e-12);
  EXPECT_TRUE(m.gyroStale(0.4));
  m.addGyro(0.4, 0.0);
  EXPECT_FALSE(m.gyroStale(0.45));
}

TEST(OdometryModel, GyroSamplesAreAveragedOverTheirEncoderInterval) {
  OdometryModel m(OdometryParameters{});
  m.addGyro(0.0, 0.0);
  m.addEncoders(0.0, 0, 0);
  // Interval (0, 0.02]: samples 0.1 and 0.3 rad/s; one stamped 0.03 already arrived and
  // belongs to the next interval.
  m.addGyro(0.01, 0.1);
  m.addGyro(0.02, 0.3);
  m.addGyro(0.03, 1.0);
  m.addEncoders(0.02, 10, 10);
  EXPECT_NEAR(m.state().yaw_rate, 0.2, 1e-12);
  m.addGyro(0.04, 1.4);
  m.addEncoders(0.04, 20, 20);
  EXPECT_NEAR(m.state().yaw_rate, 1.2, 1e-12);
  // No sample inside (0.04, 0.06]: the latest one before (still fresh) is used.
  m.addEncoders(0.06, 30, 30);
  EXPECT_NEAR(m.state().yaw_rate, 1.4, 1e-12);
  EXPECT_NEAR(m.state().yaw, 0.02 * (0.2 + 1.2 + 1.4), 1e-12);
  EXPECT_EQ(m.state().heading_used, HeadingSource::Gyro);
}

TEST(OdometryModel, CovarianceGrowsWithDistanceAndTime) {
  OdometryParameters p;
  OdometryModel m(p);
  Drive d;
  d.duration = 4.0;
  drive(m, d);
  const Eigen::Matrix3d c1 = m.state().covariance;
  drive(m, d, 4.02);
  const Eigen::Matrix3d c2 = m.state().covariance;
  // Along track: var = sigma_distance^2 * distance (+ quantisation): 6 m then 12 m.
  EXPECT_NEAR(c1(0, 0), p.sigma_distance * p.sigma_distance * 6.0, 2e-5);
  EXPECT_GT(c2(0, 0), 1.9 * c1(0, 0));
  // Across track: grows faster than linearly (heading error times distance).
  EXPECT_GT(c2(1, 1), 4.0 * c1(1, 1));
  EXPECT_GT(c2(2, 2), c1(2, 2));
  // Standing still with the gyro: position variance constant, heading variance grows.
  OdometryModel s(p);
  Drive still;
  still.v = 0.0;
  still.duration = 10.0;
  drive(s, still);
  EXPECT_NEAR(s.state().covariance(0, 0), 0.0, 1e-5);
  // sigma_gyro_rate^2 T + sigma_gyro_bias^2 * sum dt^2 over 10 s (500 encoder steps of 0.02 s).
  EXPECT_NEAR(s.state().covariance(2, 2),
              p.sigma_gyro_rate * p.sigma_gyro_rate * 10.0 +
                  p.sigma_gyro_bias * p.sigma_gyro_bias * 500.0 * 0.02 * 0.02,
              1e-9);
  EXPECT_TRUE(s.state().covariance.isApprox(s.state().covariance.transpose()));
}

TEST(OdometryParameters, ValidationNamesTheParameterAndValue) {
  OdometryParameters p;
  p.wheel_radius = -0.42;
  try {
    p.validate();
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("wheel_radius = -0.42"), std::string::npos) << e.what();
  }
  p = OdometryParameters{};
  p.encoder_scale = 3.0;
  EXPECT_THROW(OdometryModel m(p), std::invalid_argument);
}

TEST(OdometryParameters, YamlErrorsNameFileFieldAndValue) {
  using orchard_common::DataFileError;
  auto expectError = [](const std::string& text, const std::string& field,
                        const std::string& value) {
    try {
      orchard_drivers::parseOdometryParameters(text, "odo.yaml");
      ADD_FAILURE() << "no error for " << text;
    } catch (const DataFileError& e) {
      EXPECT_EQ(e.file(), "odo.yaml");
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_EQ(e.value(), value) << e.what();
      EXPECT_NE(std::string(e.what()).find("odo.yaml"), std::string::npos);
    }
  };
  expectError("wheel_radius: -1\n", "wheel_radius", "'-1'");
  expectError("encoder_scale: abc\n", "encoder_scale", "'abc'");
  expectError("heading_source: compass\n", "heading_source", "'compass'");
  expectError("counts_per_rev: 20.5\n", "counts_per_rev", "'20.5'");
  expectError("wheel_radius: 0.42\nwheelradius: 0.4\n", "wheelradius", "");  // a typo
  // A missing file names the file.
  try {
    orchard_drivers::loadOdometryParameters("/nonexistent/odometry.yaml");
    FAIL() << "no error";
  } catch (const DataFileError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/odometry.yaml");
  }
}

TEST(OdometryParameters, FormatRoundTripsAndTheDefaultFileIsTheSimulatedTractor) {
  OdometryParameters p;
  p.encoder_scale = 1.0321;
  p.steering_offset = -0.0123;
  p.gyro_bias = 0.0041;
  p.heading_source = HeadingSource::EncodersDifferential;
  const std::string path = ::testing::TempDir() + "odometry_roundtrip.yaml";
  {
    std::ofstream f(path);
    f << orchard_drivers::formatOdometryParameters(p, "a header\nof two lines");
  }
  const auto r = orchard_drivers::loadOdometryParameters(path);
  std::remove(path.c_str());
  EXPECT_DOUBLE_EQ(r.encoder_scale, 1.0321);
  EXPECT_DOUBLE_EQ(r.steering_offset, -0.0123);
  EXPECT_DOUBLE_EQ(r.gyro_bias, 0.0041);
  EXPECT_EQ(r.heading_source, HeadingSource::EncodersDifferential);

  // config/odometry.yaml: the geometry of orchard_sim::TractorParams / OdometryParams.
  const auto d = orchard_drivers::loadOdometryParameters(
      std::string(ORCHARD_REPO_DIR) + "/src/orchard_drivers/config/odometry.yaml");
  EXPECT_DOUBLE_EQ(d.wheel_radius, 0.42);
  EXPECT_DOUBLE_EQ(d.track_width, 1.3);
  EXPECT_DOUBLE_EQ(d.wheelbase, 1.9);
  EXPECT_EQ(d.counts_per_rev, 2048);
  EXPECT_DOUBLE_EQ(d.gyro_bias, 0.001);  // the simulator's constant gyro bias
  EXPECT_EQ(d.heading_source, HeadingSource::Gyro);
}
