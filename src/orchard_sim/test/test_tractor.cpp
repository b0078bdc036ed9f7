// Tractor kinematics: bicycle model on the rear axle, limits, slip, wheel angles.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "orchard_sim/tractor.hpp"

namespace orchard_sim {
namespace {

TractorParams noSlip() {
  TractorParams p;
  p.slip_base = 0.0;
  p.slip_per_rad = 0.0;
  p.lateral_slip_per_rad = 0.0;
  p.slip_jitter = 0.0;
  return p;
}

// Drives until the wheel speed has settled at `v` (acceleration limit) on a straight line.
void settle(Tractor& t, double v, double steering, std::mt19937_64& rng, double dt = 0.05) {
  const double t_settle = std::abs(v) / t.params().max_acceleration +
                          t.params().max_steering_angle() / t.params().max_steering_rate + 1.0;
  for (double s = 0.0; s < t_settle; s += dt) t.step(dt, v, steering, rng);
}

TEST(Tractor, MaxSteeringAngleFromMinimumTurningRadius) {
  TractorParams p;
  EXPECT_NEAR(p.max_steering_angle(), std::atan(1.9 / 4.5), 1e-12);
}

TEST(Tractor, StraightLineWithoutSlipIsExactlyVt) {
  std::mt19937_64 rng(1);
  Tractor t(noSlip(), 10.0, -5.0, 0.3);
  settle(t, 2.0, 0.0, rng);
  const TractorState a = t.state();
  const double dt = 0.05;
  for (int i = 0; i < 400; ++i) t.step(dt, 2.0, 0.0, rng);
  const TractorState& b = t.state();
  // Exact arc integration: for constant inputs there is no discretisation error.
  EXPECT_NEAR(std::hypot(b.x - a.x, b.y - a.y), 2.0 * 400 * dt, 1e-9);
  EXPECT_NEAR(std::atan2(b.y - a.y, b.x - a.x), 0.3, 1e-12);
  EXPECT_NEAR(b.yaw, 0.3, 1e-12);
  EXPECT_NEAR(b.speed, 2.0, 1e-12);
}

TEST(Tractor, StraightLineWithSlipIsShorterBySlip) {
  TractorParams p;  // default slip: 1 % base, 0.5 % jitter
  std::mt19937_64 rng(7);
  Tractor t(p, 0.0, 0.0, M_PI / 2.0);
  settle(t, 1.5, 0.0, rng);
  const TractorState a = t.state();
  const double dt = 0.05;
  const int n = 400;
  for (int i = 0; i < n; ++i) t.step(dt, 1.5, 0.0, rng);
  const double d = std::hypot(t.state().x - a.x, t.state().y - a.y);
  const double vt = 1.5 * n * dt;
  // Ground distance = v t (1 - mean slip); the mean of n independent jitters has a standard
  // deviation of slip_jitter / sqrt(n): 5 sigma of that bounds the deviation.
  const double tol = 5.0 * p.slip_jitter / std::sqrt(static_cast<double>(n));
  EXPECT_NEAR(d / vt, 1.0 - p.slip_base, tol);
  EXPECT_LT(d, vt);
  EXPECT_NEAR(t.state().x, 0.0, 1e-9);  // straight north
}

TEST(Tractor, FullCircleAtMaxSteeringHasMinimumTurningRadius) {
  TractorParams p = noSlip();
  std::mt19937_64 rng(1);
  Tractor t(p, 0.0, 0.0, 0.0);
  settle(t, 1.0, 5.0, rng);  // over-large command: clamped to the maximum angle
  EXPECT_NEAR(t.state().steering_angle, p.max_steering_angle(), 1e-12);
  // One revolution: collect the rear-axle positions and fit a circle (Kasa least squares).
  const double dt = 0.05;
  const double period = 2.0 * M_PI * p.min_turning_radius / 1.0;
  const int n = static_cast<int>(period / dt);
  Eigen::MatrixXd A(n, 3);
  Eigen::VectorXd b(n);
  double yaw_total = 0.0, prev_yaw = t.state().yaw;
  for (int i = 0; i < n; ++i) {
    t.step(dt, 1.0, 5.0, rng);
    const double x = t.state().x, y = t.state().y;
    A.row(i) << x, y, 1.0;
    b(i) = -(x * x + y * y);
    yaw_total += std::remainder(t.state().yaw - prev_yaw, 2.0 * M_PI);
    prev_yaw = t.state().yaw;
  }
  const Eigen::Vector3d c = A.colPivHouseholderQr().solve(b);
  const double radius = std::sqrt(0.25 * (c(0) * c(0) + c(1) * c(1)) - c(2));
  // Kinematics: R = wheelbase / tan(max steering) = min_turning_radius, exact integration.
  EXPECT_NEAR(radius, p.min_turning_radius, 1e-6);
  EXPECT_NEAR(yaw_total, n * dt * 1.0 / p.min_turning_radius, 1e-9);
  EXPECT_GT(yaw_total, 2.0 * M_PI - 1.0 * dt / p.min_turning_radius - 1e-9);
  EXPECT_NEAR(t.state().yaw_rate, 1.0 / p.min_turning_radius, 1e-12);
}

TEST(Tractor, SteeringRateIsLimited) {
  TractorParams p;
  std::mt19937_64 rng(3);
  Tractor t(p, 0.0, 0.0, 0.0);
  const double dt = 0.02;
  double prev = t.state().steering_angle;
  int steps_to_max = -1;
  for (int i = 0; i < 200; ++i) {
    const double cmd = i < 100 ? 1.0 : -1.0;  // full lock left, then full lock right
    t.step(dt, 1.0, cmd, rng);
    const double d = t.state().steering_angle;
    EXPECT_LE(std::abs(d - prev), p.max_steering_rate * dt + 1e-12);
    EXPECT_LE(std::abs(d), p.max_steering_angle() + 1e-12);
    if (steps_to_max < 0 && d >= p.max_steering_angle() - 1e-12) steps_to_max = i + 1;
    prev = d;
  }
  // Reaching the maximum angle takes max_angle / rate seconds (rounded up to a step).
  EXPECT_EQ(
      steps_to_max,
      static_cast<int>(std::ceil(p.max_steering_angle() / (p.max_steering_rate * dt) - 1e-9)));
  EXPECT_NEAR(t.state().steering_angle, -p.max_steering_angle(), 1e-12);
}

TEST(Tractor, SpeedAndAccelerationLimits) {
  TractorParams p;
  std::mt19937_64 rng(4);
  Tractor t(p, 0.0, 0.0, 0.0);
  const double dt = 0.05;
  double prev_wheel = 0.0;
  for (int i = 0; i < 200; ++i) {
    t.step(dt, 10.0, 0.0, rng);
    const double wheel = t.state().speed / (1.0 - t.state().slip);
    EXPECT_LE(wheel - prev_wheel, p.max_acceleration * dt + 1e-12);
    EXPECT_LE(wheel, p.max_speed + 1e-12);
    prev_wheel = wheel;
  }
  EXPECT_NEAR(prev_wheel, p.max_speed, 1e-12);
  // Reverse, without a trailer: down to -max_reverse_speed.
  for (int i = 0; i < 300; ++i) t.step(dt, -10.0, 0.0, rng);
  EXPECT_NEAR(t.state().speed / (1.0 - t.state().slip), -p.max_reverse_speed, 1e-12);
}

TEST(Tractor, NoReversingWithTrailer) {
  TractorParams p;
  p.trailer = true;
  std::mt19937_64 rng(5);
  Tractor t(p, 3.0, 4.0, 1.0);
  settle(t, 1.0, 0.0, rng);
  for (int i = 0; i < 400; ++i) {
    t.step(0.05, -1.0, 0.2, rng);
    EXPECT_GE(t.state().speed, 0.0);
  }
  EXPECT_NEAR(t.state().speed, 0.0, 1e-12);
  // Standing still: a reverse command does not move it.
  const TractorState a = t.state();
  for (int i = 0; i < 100; ++i) t.step(0.05, -1.0, 0.0, rng);
  EXPECT_NEAR(t.state().x, a.x, 1e-12);
  EXPECT_NEAR(t.state().y, a.y, 1e-12);
}

TEST(Tractor, WheelAnglesFollowDistanceOverRadiusAndSlip) {
  TractorParams p;  // full slip model
  p.slip_jitter = 0.01;
  std::mt19937_64 rng(6);
  Tractor t(p, 0.0, 0.0, 0.0);
  const double dt = 0.05;
  double sum_expected_mean = 0.0;
  for (int i = 0; i < 1200; ++i) {
    const TractorState a = t.state();
    const double steer = 0.35 * std::sin(0.01 * i);  // weaving, slip varies with steering
    t.step(dt, 1.5, steer, rng);
    const TractorState& b = t.state();
    const double dl = b.left_wheel_angle - a.left_wheel_angle;
    const double dr = b.right_wheel_angle - a.right_wheel_angle;
    const double dyaw = std::remainder(b.yaw - a.yaw, 2.0 * M_PI);
    // Arc length of the step from its chord and heading change: s = c * (dyaw/2)/sin(dyaw/2).
    const double chord = std::hypot(b.x - a.x, b.y - a.y);
    const double arc = std::abs(dyaw) < 1e-9 ? chord : chord * 0.5 * dyaw / std::sin(0.5 * dyaw);
    // Mean wheel rotation = ground distance / radius / (1 - slip).
    EXPECT_NEAR(0.5 * (dl + dr), arc / (p.rear_wheel_radius * (1.0 - b.slip)), 1e-9);
    // Differential: (right - left) * radius * (1 - slip) / track = heading change.
    EXPECT_NEAR((dr - dl) * p.rear_wheel_radius * (1.0 - b.slip) / p.track_width, dyaw, 1e-9);
    sum_expected_mean += arc / (p.rear_wheel_radius * (1.0 - b.slip));
  }
  const TractorState& s = t.state();
  EXPECT_NEAR(0.5 * (s.left_wheel_angle + s.right_wheel_angle), sum_expected_mean, 1e-6);
  // The slip grows in turns: base + per_rad * |steering| (+ jitter).
  EXPECT_GT(s.slip, 0.0);
}

TEST(Tractor, DeterministicForASeed) {
  TractorParams p;
  auto run = [&](std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    Tractor t(p, 0.0, 0.0, 0.0);
    for (int i = 0; i < 500; ++i) t.step(0.05, 2.0, 0.2, rng);
    return t.state();
  };
  const TractorState a = run(11), b = run(11), c = run(12);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.left_wheel_angle, b.left_wheel_angle);
  EXPECT_NE(a.x, c.x);
}

}  // namespace
}  // namespace orchard_sim
