// Car-like tractor kinematics (bicycle model on the rear axle) with steering-rate, speed
// and acceleration limits, wheel slip that grows in turns, and an optional trailer hitch
// that forbids reversing. ROS-free; deterministic given the Rng.
#pragma once

#include <Eigen/Core>
#include <random>

namespace orchard_sim {

struct TractorParams {
  double wheelbase = 1.9;           ///< m, rear axle to front axle
  double track_width = 1.3;         ///< m, between the rear wheels (encoders)
  double rear_wheel_radius = 0.42;  ///< m
  double min_turning_radius = 4.5;  ///< m, at the rear axle centre
  double max_steering_rate = 0.6;   ///< rad/s
  double max_speed = 3.0;           ///< m/s forward
  double max_reverse_speed = 1.0;   ///< m/s
  double max_acceleration = 0.8;    ///< m/s^2
  // Slip: the ground speed is the wheel speed times (1 - s) with
  // s = slip_base + slip_per_rad * |steering angle| (+ small random jitter); the yaw rate
  // is the kinematic one times (1 - lateral_slip_per_rad * |steering angle|).
  double slip_base = 0.01;
  double slip_per_rad = 0.08;
  double lateral_slip_per_rad = 0.10;
  double slip_jitter = 0.005;         ///< std of the random slip part
  bool trailer = false;               ///< no reversing when true
  double laser_height = 0.55;         ///< mount heights above ground, m (sensor frames)
  double max_steering_angle() const;  ///< atan(wheelbase / min_turning_radius)
};

/// Ground truth of the tractor (base_link = rear axle centre on the ground).
struct TractorState {
  double t = 0.0;
  double x = 0.0, y = 0.0, yaw = 0.0;  ///< map frame, yaw CCW from east (REP-103)
  double speed = 0.0;                  ///< ground speed along base_link x, m/s
  double yaw_rate = 0.0;               ///< rad/s, true
  double steering_angle = 0.0;         ///< rad, true front-wheel angle
  double left_wheel_angle = 0.0;       ///< rad, integrated rear wheel rotation (for encoders)
  double right_wheel_angle = 0.0;
  double slip = 0.0;  ///< current longitudinal slip
};

class Tractor {
 public:
  Tractor(const TractorParams& params, double x, double y, double yaw);
  /// Advances by dt toward the commanded speed and steering angle, within the limits
  /// (reverse commands are clamped to 0 with a trailer).
  void step(double dt, double cmd_speed, double cmd_steering, std::mt19937_64& rng);
  const TractorState& state() const { return state_; }
  const TractorParams& params() const { return params_; }

 private:
  TractorParams params_;
  TractorState state_;
};

}  // namespace orchard_sim
