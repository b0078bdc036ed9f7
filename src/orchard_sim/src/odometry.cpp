// Odometry instruments: quadrature wheel encoders, steering-angle transducer, rate gyro,
// with their noise and the scripted encoder / steering / gyro faults.
// Each sensor draws the same number of random numbers per call whatever the faults, so a
// faulty run and a fault-free run with the same seed differ exactly by the fault.
#include <cmath>

#include "orchard_sim/sensors.hpp"

namespace orchard_sim {

namespace {

constexpr double kSteeringQuantum = 0.001;  ///< rad, transducer resolution

double gauss(Rng& rng) { return std::normal_distribution<double>(0.0, 1.0)(rng); }

double magnitudeAt(const FaultSpec& f, std::size_t i, double fallback) {
  return i < f.magnitude.size() ? f.magnitude[i] : fallback;
}

std::int64_t countsOf(double wheel_angle, int counts_per_rev) {
  return static_cast<std::int64_t>(std::llround(wheel_angle / (2.0 * M_PI) * counts_per_rev));
}

}  // namespace

OdometrySensors::OdometrySensors(const OdometryParams& p, std::uint64_t seed) : p_(p), rng_(seed) {}

bool OdometrySensors::encoders(const TractorState& truth, const Scenario& s, EncoderData& out) {
  const FaultSpec* f = activeFault(s, "encoder", truth.t);
  // The counts follow the reported wheel angle = true angle + offset. The offset grows with
  // (factor - 1) x the true increment: scale -> factor k (counts grow k times as fast, no jump
  // at the start, the extra counts stay after the end), freeze -> 0 (counts stuck, resume from
  // there), dropout -> 1 (the counter keeps counting, only the messages are lost).
  double factor = 1.0;
  if (f != nullptr && f->type == "scale") factor = magnitudeAt(*f, 0, 1.0);
  if (f != nullptr && f->type == "freeze") factor = 0.0;
  if (enc_started_) {
    enc_left_offset_ += (factor - 1.0) * (truth.left_wheel_angle - last_left_angle_);
    enc_right_offset_ += (factor - 1.0) * (truth.right_wheel_angle - last_right_angle_);
  }
  enc_started_ = true;
  last_left_angle_ = truth.left_wheel_angle;
  last_right_angle_ = truth.right_wheel_angle;
  if (f != nullptr && f->type == "dropout") return false;
  last_enc_.stamp = truth.t;
  last_enc_.left = countsOf(truth.left_wheel_angle + enc_left_offset_, p_.encoder_counts_per_rev);
  last_enc_.right =
      countsOf(truth.right_wheel_angle + enc_right_offset_, p_.encoder_counts_per_rev);
  out = last_enc_;
  return true;
}

bool OdometrySensors::steering(const TractorState& truth, const Scenario& s, SteeringData& out) {
  const double noise = p_.steering_sigma * gauss(rng_);
  const FaultSpec* f = activeFault(s, "steering", truth.t);
  if (f != nullptr && f->type == "dropout") {
    out = {truth.t, last_steer_.angle, false};
    return false;
  }
  if (f != nullptr && f->type == "freeze" && last_steer_.valid) {
    out = last_steer_;  // the stuck value, fresh stamp
    out.stamp = truth.t;
    return true;
  }
  double angle = truth.steering_angle + p_.steering_offset + noise;
  if (f != nullptr && f->type == "offset") angle += magnitudeAt(*f, 0, 0.0);
  angle = std::round(angle / kSteeringQuantum) * kSteeringQuantum;
  last_steer_ = {truth.t, angle, true};
  out = last_steer_;
  return true;
}

bool OdometrySensors::gyro(const TractorState& truth, const Scenario& s, GyroData& out) {
  // Bias random walk: N(0, walk^2 dt) increments between calls (also while faulty / silent).
  const double walk_step = gauss(rng_);
  const double noise = p_.gyro_sigma * gauss(rng_);
  if (last_gyro_t_ >= 0.0 && truth.t > last_gyro_t_) {
    gyro_walk_ += p_.gyro_bias_walk * std::sqrt(truth.t - last_gyro_t_) * walk_step;
  }
  if (last_gyro_t_ < 0.0 || truth.t > last_gyro_t_) last_gyro_t_ = truth.t;

  const FaultSpec* f = activeFault(s, "gyro", truth.t);
  if (f != nullptr && f->type == "dropout") {
    out = {truth.t, last_gyro_.yaw_rate, false};
    return false;
  }
  if (f != nullptr && f->type == "freeze" && last_gyro_.valid) {
    out = last_gyro_;
    out.stamp = truth.t;
    return true;
  }
  // Scale fault: a wrong scale factor acts on the sensed rate, not on the bias.
  const double scale = (f != nullptr && f->type == "scale") ? magnitudeAt(*f, 0, 1.0) : 1.0;
  double rate = scale * truth.yaw_rate + p_.gyro_bias + gyro_walk_ + noise;
  if (f != nullptr && f->type == "bias") rate += magnitudeAt(*f, 0, 0.0);
  last_gyro_ = {truth.t, rate, true};
  out = last_gyro_;
  return true;
}

}  // namespace orchard_sim
