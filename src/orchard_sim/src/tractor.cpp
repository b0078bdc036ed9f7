// Car-like tractor kinematics: bicycle model on the rear axle (base_link), with the limits
// and the slip model documented in tractor.hpp.
//
// The commanded speed is the WHEEL (drive-train) speed the tractor's speed controller
// regulates; the ground speed is the wheel speed times (1 - slip). Each step first moves
// the steering angle and the wheel speed toward the commands within their rate limits,
// then integrates the pose exactly along the arc given by the step's mean ground speed
// and mean yaw rate (exact for constant inputs over dt).
#include "orchard_sim/tractor.hpp"

#include <algorithm>
#include <cmath>

#include "orchard_common/geometry.hpp"

namespace orchard_sim {

double TractorParams::max_steering_angle() const {
  return std::atan(wheelbase / min_turning_radius);
}

Tractor::Tractor(const TractorParams& params, double x, double y, double yaw) : params_(params) {
  state_.x = x;
  state_.y = y;
  state_.yaw = orchard_common::wrapAngle(yaw);
  state_.slip = params_.slip_base;
}

namespace {

double moveToward(double current, double target, double max_change) {
  return current + std::clamp(target - current, -max_change, max_change);
}

// Longitudinal slip at steering angle delta, plus the random part drawn by the caller.
double slipAt(const TractorParams& p, double delta, double jitter) {
  // Slip stays in [0, 0.5): beyond that the model (and any real tractor) is not driving.
  return std::clamp(p.slip_base + p.slip_per_rad * std::abs(delta) + jitter, 0.0, 0.49);
}

// Yaw rate of the bicycle model at ground speed v and steering delta, with lateral slip.
double yawRateAt(const TractorParams& p, double v, double delta) {
  const double lateral = std::clamp(1.0 - p.lateral_slip_per_rad * std::abs(delta), 0.0, 1.0);
  return v * std::tan(delta) / p.wheelbase * lateral;
}

}  // namespace

void Tractor::step(double dt, double cmd_speed, double cmd_steering, std::mt19937_64& rng) {
  if (!(dt > 0.0) || !std::isfinite(dt)) return;
  if (!std::isfinite(cmd_speed)) cmd_speed = 0.0;  // a broken command stops, never poisons
  if (!std::isfinite(cmd_steering)) cmd_steering = state_.steering_angle;
  const TractorParams& p = params_;
  const double max_delta = p.max_steering_angle();

  // Steering: angle and rate limits.
  const double delta0 = state_.steering_angle;
  const double delta_cmd = std::clamp(cmd_steering, -max_delta, max_delta);
  const double delta1 = moveToward(delta0, delta_cmd, p.max_steering_rate * dt);

  // Wheel speed: speed limits (no reversing with a trailer) and acceleration limit.
  const double min_speed = p.trailer ? 0.0 : -p.max_reverse_speed;
  const double wheel0 = state_.speed / (1.0 - state_.slip);
  const double wheel_cmd = std::clamp(cmd_speed, min_speed, p.max_speed);
  const double wheel1 = moveToward(wheel0, wheel_cmd, p.max_acceleration * dt);

  // Slip for this step (random jitter from the rng, so a run is deterministic per seed).
  double jitter = 0.0;
  if (p.slip_jitter > 0.0) {
    std::normal_distribution<double> n(0.0, p.slip_jitter);
    jitter = n(rng);
  }
  const double delta_mid = 0.5 * (delta0 + delta1);
  const double slip = slipAt(p, delta_mid, jitter);

  // Means over the step: ground speed and yaw rate.
  const double wheel_mid = 0.5 * (wheel0 + wheel1);
  const double v = wheel_mid * (1.0 - slip);
  const double w = yawRateAt(p, v, delta_mid);

  // Exact integration along the arc (straight line when the yaw rate vanishes).
  const double yaw0 = state_.yaw;
  const double dyaw = w * dt;
  if (std::abs(dyaw) < 1e-9) {
    const double c = std::cos(yaw0 + 0.5 * dyaw), s = std::sin(yaw0 + 0.5 * dyaw);
    state_.x += v * dt * c;
    state_.y += v * dt * s;
  } else {
    const double r = v / w;  // signed radius of the rear-axle path
    state_.x += r * (std::sin(yaw0 + dyaw) - std::sin(yaw0));
    state_.y += r * (std::cos(yaw0) - std::cos(yaw0 + dyaw));
  }
  state_.yaw = orchard_common::wrapAngle(yaw0 + dyaw);

  // Rear wheels: ground speed of each wheel v -+ w * track / 2, wheel surface speed that
  // divided by (1 - slip), rotation = surface distance / radius.
  const double half_track = 0.5 * p.track_width;
  const double k = dt / ((1.0 - slip) * p.rear_wheel_radius);
  state_.left_wheel_angle += (v - w * half_track) * k;
  state_.right_wheel_angle += (v + w * half_track) * k;

  state_.t += dt;
  state_.steering_angle = delta1;
  state_.slip = slip;
  // State at the end of the step: ground speed from the final wheel speed.
  state_.speed = wheel1 * (1.0 - slip);
  state_.yaw_rate = yawRateAt(p, state_.speed, delta1);
}

}  // namespace orchard_sim
