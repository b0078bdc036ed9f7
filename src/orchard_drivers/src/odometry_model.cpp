// Wheel odometry: input checks, heading-source selection with staleness fallback, exact arc
// integration and covariance propagation (model and noise documented in odometry_model.hpp).
#include "orchard_drivers/odometry_model.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "orchard_common/data_file.hpp"
#include "orchard_common/geometry.hpp"

namespace orchard_drivers {

std::string toString(HeadingSource s) {
  switch (s) {
    case HeadingSource::Gyro:
      return "gyro";
    case HeadingSource::Steering:
      return "steering";
    case HeadingSource::EncodersDifferential:
      return "encoders-differential";
  }
  return "gyro";
}

std::optional<HeadingSource> headingSourceFromString(const std::string& s) {
  if (s == "gyro") return HeadingSource::Gyro;
  if (s == "steering") return HeadingSource::Steering;
  if (s == "encoders-differential") return HeadingSource::EncodersDifferential;
  return std::nullopt;
}

double OdometryParameters::metresPerCount() const {
  return 2.0 * M_PI * wheel_radius / (static_cast<double>(counts_per_rev) * encoder_scale);
}

namespace {

std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

void require(bool ok, const char* name, double value, const char* what) {
  if (!ok) {
    throw std::invalid_argument(std::string("odometry parameter ") + name + " = " + num(value) +
                                ": " + what);
  }
}

}  // namespace

void OdometryParameters::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto finite = [](double v) { return std::isfinite(v); };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  require(positive(wheel_radius) && wheel_radius < 5.0, "wheel_radius", wheel_radius,
          "must be in (0, 5) m");
  require(positive(track_width) && track_width < 10.0, "track_width", track_width,
          "must be in (0, 10) m");
  require(positive(wheelbase) && wheelbase < 20.0, "wheelbase", wheelbase, "must be in (0, 20) m");
  require(counts_per_rev > 0, "counts_per_rev", counts_per_rev, "must be a positive integer");
  require(positive(encoder_scale) && encoder_scale > 0.5 && encoder_scale < 2.0, "encoder_scale",
          encoder_scale, "must be in (0.5, 2) (indicated / true distance)");
  require(finite(steering_offset) && std::abs(steering_offset) < 0.5, "steering_offset",
          steering_offset, "must be in (-0.5, 0.5) rad");
  require(finite(gyro_bias) && std::abs(gyro_bias) < 0.5, "gyro_bias", gyro_bias,
          "must be in (-0.5, 0.5) rad/s");
  require(positive(gyro_timeout), "gyro_timeout", gyro_timeout, "must be > 0 s");
  require(positive(steering_timeout), "steering_timeout", steering_timeout, "must be > 0 s");
  require(positive(max_wheel_speed), "max_wheel_speed", max_wheel_speed, "must be > 0 m/s");
  require(max_consecutive_rejects >= 1, "max_consecutive_rejects", max_consecutive_rejects,
          "must be >= 1");
  require(nonneg(sigma_distance), "sigma_distance", sigma_distance, "must be >= 0");
  require(nonneg(sigma_gyro_rate), "sigma_gyro_rate", sigma_gyro_rate, "must be >= 0");
  require(nonneg(sigma_gyro_bias), "sigma_gyro_bias", sigma_gyro_bias, "must be >= 0");
  require(nonneg(sigma_steering), "sigma_steering", sigma_steering, "must be >= 0");
  require(nonneg(sigma_heading_per_m), "sigma_heading_per_m", sigma_heading_per_m, "must be >= 0");
}

namespace {

OdometryParameters fromNode(const orchard_common::DataNode& n) {
  if (!n.isMap()) n.fail("expected a map of odometry parameters");
  n.allowOnly({"wheel_radius", "track_width", "wheelbase", "counts_per_rev", "encoder_scale",
               "steering_offset", "gyro_bias", "heading_source", "gyro_timeout", "steering_timeout",
               "max_wheel_speed", "max_consecutive_rejects", "sigma_distance", "sigma_gyro_rate",
               "sigma_gyro_bias", "sigma_steering", "sigma_heading_per_m", "calibration"});
  OdometryParameters p;
  auto rd = [&](const char* key, double& out, double lo, double hi) {
    if (n.has(key)) out = n[key].asDouble(lo, hi);
  };
  const double inf = std::numeric_limits<double>::max();
  rd("wheel_radius", p.wheel_radius, 1e-3, 5.0);
  rd("track_width", p.track_width, 1e-3, 10.0);
  rd("wheelbase", p.wheelbase, 1e-3, 20.0);
  if (n.has("counts_per_rev"))
    p.counts_per_rev = static_cast<int>(n["counts_per_rev"].asInt(1, 1 << 24));
  rd("encoder_scale", p.encoder_scale, 0.5 + 1e-9, 2.0 - 1e-9);
  rd("steering_offset", p.steering_offset, -0.5 + 1e-9, 0.5 - 1e-9);
  rd("gyro_bias", p.gyro_bias, -0.5 + 1e-9, 0.5 - 1e-9);
  if (n.has("heading_source")) {
    const auto hs = headingSourceFromString(n["heading_source"].asString());
    if (!hs) n["heading_source"].fail("expected gyro, steering or encoders-differential");
    p.heading_source = *hs;
  }
  rd("gyro_timeout", p.gyro_timeout, 1e-6, inf);
  rd("steering_timeout", p.steering_timeout, 1e-6, inf);
  rd("max_wheel_speed", p.max_wheel_speed, 1e-6, inf);
  if (n.has("max_consecutive_rejects")) {
    p.max_consecutive_rejects = static_cast<int>(n["max_consecutive_rejects"].asInt(1, 1000000));
  }
  rd("sigma_distance", p.sigma_distance, 0.0, inf);
  rd("sigma_gyro_rate", p.sigma_gyro_rate, 0.0, inf);
  rd("sigma_gyro_bias", p.sigma_gyro_bias, 0.0, inf);
  rd("sigma_steering", p.sigma_steering, 0.0, inf);
  rd("sigma_heading_per_m", p.sigma_heading_per_m, 0.0, inf);
  if (n.has("calibration") && !n["calibration"].isMap()) {
    n["calibration"].fail("expected a map (the calibration report)");
  }
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    n.fail(e.what());
  }
  return p;
}

}  // namespace

OdometryParameters loadOdometryParameters(const std::string& path) {
  return fromNode(orchard_common::DataNode::loadFile(path));
}

OdometryParameters parseOdometryParameters(const std::string& text, const std::string& source) {
  return fromNode(orchard_common::DataNode::loadString(text, source));
}

std::string formatOdometryParameters(const OdometryParameters& p, const std::string& header) {
  std::ostringstream o;
  std::istringstream h(header);
  for (std::string line; std::getline(h, line);) o << "# " << line << "\n";
  o << std::setprecision(10);
  o << "wheel_radius: " << p.wheel_radius << "\n"
    << "track_width: " << p.track_width << "\n"
    << "wheelbase: " << p.wheelbase << "\n"
    << "counts_per_rev: " << p.counts_per_rev << "\n"
    << "encoder_scale: " << p.encoder_scale << "\n"
    << "steering_offset: " << p.steering_offset << "\n"
    << "gyro_bias: " << p.gyro_bias << "\n"
    << "heading_source: " << toString(p.heading_source) << "\n"
    << "gyro_timeout: " << p.gyro_timeout << "\n"
    << "steering_timeout: " << p.steering_timeout << "\n"
    << "max_wheel_speed: " << p.max_wheel_speed << "\n"
    << "max_consecutive_rejects: " << p.max_consecutive_rejects << "\n"
    << "sigma_distance: " << p.sigma_distance << "\n"
    << "sigma_gyro_rate: " << p.sigma_gyro_rate << "\n"
    << "sigma_gyro_bias: " << p.sigma_gyro_bias << "\n"
    << "sigma_steering: " << p.sigma_steering << "\n"
    << "sigma_heading_per_m: " << p.sigma_heading_per_m << "\n";
  return o.str();
}

OdometryModel::OdometryModel(const OdometryParameters& params) : p_(params) {
  p_.validate();
  state_.heading_used = p_.heading_source;
}

void OdometryModel::reset() {
  const HeadingSource h = state_.heading_used;
  state_ = OdometryState{};
  state_.heading_used = h;
  state_.stamp = last_enc_stamp_;
}

bool OdometryModel::gyroStale(double stamp) const {
  return gyro_.empty() || stamp - gyro_.back().first > p_.gyro_timeout;
}

bool OdometryModel::steeringStale(double stamp) const {
  return !have_steering_ || stamp - steering_stamp_ > p_.steering_timeout;
}

void OdometryModel::addSteering(double stamp, double angle) {
  if (!std::isfinite(stamp) || !std::isfinite(angle)) return;
  if (have_steering_ && stamp < steering_stamp_) ++stats_.steering_resets;
  have_steering_ = true;
  steering_stamp_ = stamp;
  steering_angle_ = angle;
}

void OdometryModel::addGyro(double stamp, double yaw_rate) {
  if (!std::isfinite(stamp) || !std::isfinite(yaw_rate)) return;
  if (!gyro_.empty() && stamp < gyro_.back().first) {
    ++stats_.gyro_resets;  // time went backwards: the samples kept belong to another time line
    gyro_.clear();
  }
  gyro_.emplace_back(stamp, yaw_rate);
  if (gyro_.size() > 10000) gyro_.pop_front();  // no encoders for a long time: bounded
}

OdometryModel::EncoderResult OdometryModel::addEncoders(double stamp, std::int64_t left,
                                                        std::int64_t right) {
  ++stats_.encoder_messages;
  if (!std::isfinite(stamp)) return EncoderResult::Rejected;
  auto takeReference = [&]() {
    have_counts_ = true;
    last_enc_stamp_ = stamp;
    last_left_ = left;
    last_right_ = right;
    consecutive_rejects_ = 0;
  };
  if (!have_counts_) {
    takeReference();
    state_.stamp = stamp;
    return EncoderResult::First;
  }
  if (stamp == last_enc_stamp_) {
    ++stats_.duplicates;
    return EncoderResult::Duplicate;
  }
  if (stamp < last_enc_stamp_) {
    ++stats_.time_resets;
    takeReference();
    gyro_.clear();
    state_.stamp = stamp;
    state_.v = 0.0;
    state_.yaw_rate = 0.0;
    return EncoderResult::TimeReset;
  }
  const double dt = stamp - last_enc_stamp_;
  // Differences in long double would not help: int64 differences of real counters are small;
  // a wrapped or garbage counter gives a huge difference, rejected below.
  const double dl = static_cast<double>(left) - static_cast<double>(last_left_);
  const double dr = static_cast<double>(right) - static_cast<double>(last_right_);
  const double q = p_.metresPerCount();
  const double max_counts = (p_.max_wheel_speed * dt) / q + 1.0;  // + one count of quantisation
  if (std::abs(dl) > max_counts || std::abs(dr) > max_counts) {
    ++stats_.rejected_jumps;
    if (++consecutive_rejects_ >= p_.max_consecutive_rejects) {
      ++stats_.count_resets;
      takeReference();  // the counter restarted: continue from its new value
      state_.stamp = stamp;
      return EncoderResult::CountReset;
    }
    return EncoderResult::Rejected;
  }
  consecutive_rejects_ = 0;
  const double ds = 0.5 * (dl + dr) * q;
  const double d_diff = (dr - dl) * q;
  integrate(last_enc_stamp_, stamp, ds, d_diff);
  last_enc_stamp_ = stamp;
  last_left_ = left;
  last_right_ = right;
  state_.stamp = stamp;
  ++stats_.steps;
  return EncoderResult::Integrated;
}

void OdometryModel::integrate(double t0, double t, double ds, double d_diff) {
  const double q = p_.metresPerCount();
  const double dt = t - t0;
  const double v = ds / dt;
  // Heading source with fallback: gyro -> steering -> wheel difference.
  HeadingSource src = p_.heading_source;
  if (src == HeadingSource::Gyro && gyroStale(t)) {
    ++stats_.gyro_stale_steps;
    src = HeadingSource::Steering;
  }
  if (src == HeadingSource::Steering && steeringStale(t)) {
    ++stats_.steering_stale_steps;
    src = HeadingSource::EncodersDifferential;
  }
  double dpsi = 0.0, var_dpsi = 0.0, var_rate_quant = 0.0;
  switch (src) {
    case HeadingSource::Gyro: {
      // Mean of the samples in (t0, t]; none: the nearest one (the front is the latest at or
      // before t0, the next one the first after it).
      double sum = 0.0;
      long n = 0;
      for (const auto& [s, r] : gyro_) {
        if (s > t) break;
        if (s > t0) {
          sum += r;
          ++n;
        }
      }
      double rate = 0.0;
      if (n > 0) {
        rate = sum / static_cast<double>(n);
      } else {
        rate = gyro_.front().second;
        if (gyro_.size() > 1 && gyro_.front().first <= t0 && gyro_[1].first > t0 &&
            gyro_[1].first - t < t0 - gyro_.front().first) {
          rate = gyro_[1].second;
        }
      }
      dpsi = (rate - p_.gyro_bias) * dt;
      var_dpsi = p_.sigma_gyro_rate * p_.sigma_gyro_rate * dt +
                 p_.sigma_gyro_bias * p_.sigma_gyro_bias * dt * dt;
      break;
    }
    case HeadingSource::Steering: {
      const double theta = steering_angle_ - p_.steering_offset;
      const double sec2 = 1.0 + std::tan(theta) * std::tan(theta);
      dpsi = ds * std::tan(theta) / p_.wheelbase;
      const double s = p_.sigma_steering * sec2 * std::abs(ds) / p_.wheelbase;
      var_dpsi = s * s + p_.sigma_heading_per_m * p_.sigma_heading_per_m * std::abs(ds);
      break;
    }
    case HeadingSource::EncodersDifferential: {
      dpsi = d_diff / p_.track_width;
      var_dpsi = p_.sigma_heading_per_m * p_.sigma_heading_per_m * std::abs(ds);
      // Each wheel's difference of two quantised readings: variance q^2 / 6 (rate only).
      var_rate_quant = 2.0 * q * q / 6.0 / (p_.track_width * p_.track_width);
      break;
    }
  }
  // Used samples go, but the latest one at or before t stays as the next fallback.
  while (gyro_.size() > 1 && gyro_[1].first <= t) gyro_.pop_front();
  state_.heading_used = src;

  // Exact arc (constant speed and yaw rate over the step); straight when dpsi vanishes.
  const double yaw0 = state_.yaw;
  const double mid = yaw0 + 0.5 * dpsi;
  if (std::abs(dpsi) < 1e-9) {
    state_.x += ds * std::cos(mid);
    state_.y += ds * std::sin(mid);
  } else {
    const double r = ds / dpsi;
    state_.x += r * (std::sin(yaw0 + dpsi) - std::sin(yaw0));
    state_.y += r * (std::cos(yaw0) - std::cos(yaw0 + dpsi));
  }
  state_.yaw = orchard_common::wrapAngle(yaw0 + dpsi);

  // Covariance: midpoint Jacobians of the step (the chord of an arc is ds * sinc(dpsi/2)
  // along `mid`; for the steps of an encoder message dpsi << 1 and the sinc factor is 1).
  // The count quantisation does not accumulate in the pose (the counts are cumulative: the
  // distance error stays below one count), only in the velocities of a step.
  const double var_ds = p_.sigma_distance * p_.sigma_distance * std::abs(ds);
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(0, 2) = -ds * std::sin(mid);
  F(1, 2) = ds * std::cos(mid);
  Eigen::Matrix<double, 3, 2> G;
  G << std::cos(mid), -0.5 * ds * std::sin(mid), std::sin(mid), 0.5 * ds * std::cos(mid), 0.0, 1.0;
  const Eigen::Vector2d qd(var_ds, var_dpsi);
  state_.covariance = F * state_.covariance * F.transpose() + G * qd.asDiagonal() * G.transpose();

  state_.v = v;
  state_.yaw_rate = dpsi / dt;
  // The mean of the two wheels' differences of quantised readings: variance q^2 / 12.
  state_.var_v = (var_ds + q * q / 12.0) / (dt * dt);
  state_.var_yaw_rate = (var_dpsi + var_rate_quant) / (dt * dt);
  state_.distance += std::abs(ds);
}

}  // namespace orchard_drivers
