// Wheel odometry of the tractor (SPEC section 3, constraints c1-c5, measurements m1, m2, m4):
// rear-wheel quadrature encoders give the distance driven, the rate gyro (by default), the
// steering angle through the bicycle model, or the wheel difference give the rotation; the
// pose is integrated exactly along arcs. ROS-free; time comes only from the stamps given.
//
// Conventions: base_link = rear axle centre, x forward, y left, yaw CCW (REP-103); odom is
// the frame the integration starts in (pose 0, 0, 0 at the first encoder message).
//
// Encoder scale: encoder_scale is the ratio of the distance the encoders indicate (with the
// nominal wheel radius) to the true distance, i.e. counts per metre relative to nominal
// (m1 of the SPEC: delta_n = delta_L / gamma with gamma = 2 pi r / (N * encoder_scale)).
// An encoder whose counts run 5 % fast (a worn-in tyre, a bigger effective radius... or the
// simulator's scale fault with magnitude 1.05) has encoder_scale = 1.05, and the model
// computes delta_L = mean(delta_left, delta_right) * 2 pi r / N / encoder_scale.
//
// Heading (c3): gyro (default): rho = gyro - gyro_bias, the mean of the gyro samples stamped
// inside the encoder interval (t_prev, t] (or the nearest one when none fell inside it;
// samples stamped later wait for the next interval); steering: rho = v *
// tan(theta - steering_offset) / L; encoders-differential: rho = (dR - dL) / (track * dt).
// Staleness: a gyro whose latest sample is older than gyro_timeout at the encoder stamp (or
// that never sent anything) is not used: the step falls back to the steering model, and when
// the steering is stale too (steering_timeout) to the wheel difference. Each fallback is
// counted (stats()).
//
// Input checks: the first encoder message only sets the reference counts; a stamp equal to
// the last one is a duplicate (ignored); a stamp earlier than the last one (time jump
// backwards: bag loop, simulator restart) resets the reference counts without moving the
// pose; a count jump implying a wheel speed above max_wheel_speed (plus one count of
// quantisation) is rejected and counted, and after max_consecutive_rejects rejections in a
// row the new counts are taken as the reference (the counter was reset by its driver).
// A gap between encoder messages is integrated as one arc (the counts are cumulative, so
// the distance is right), with the mean gyro of the gap (or the fallback when it is stale).
//
// Noise model (documented in config/odometry.yaml, parameters in OdometryParameters): per
// step of distance ds and duration dt the errors of (ds, dpsi) are independent, zero mean,
//   var(ds)   = sigma_distance^2 * |ds|                      (slip, tyre deformation)
//   var(dpsi) = gyro:     sigma_gyro_rate^2 * dt + sigma_gyro_bias^2 * dt^2
//               steering: (sigma_steering sec^2(theta) |ds| / L)^2 + sigma_heading_per_m^2 |ds|
//               encoders: sigma_heading_per_m^2 * |ds|
// and are propagated to the pose covariance with the Jacobians of the arc step, so the
// covariance grows with the distance travelled and with time (gyro noise, bias). The count
// quantisation q does not accumulate in the pose (the counts are cumulative); it is in the
// velocity variances: var(v) = (var(ds) + q^2 / 12) / dt^2, and for the wheel difference
// var(rho) = (var(dpsi) + q^2 / (3 track^2)) / dt^2.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>

namespace orchard_drivers {

enum class HeadingSource { Gyro, Steering, EncodersDifferential };

/// "gyro", "steering", "encoders-differential".
std::string toString(HeadingSource s);
/// Parses the names above; std::nullopt for anything else.
std::optional<HeadingSource> headingSourceFromString(const std::string& s);

struct OdometryParameters {
  // Geometry (orchard_sim::TractorParams of the simulated tractor).
  double wheel_radius = 0.42;  ///< m, rear wheels (nominal)
  double track_width = 1.3;    ///< m, between the rear wheels
  double wheelbase = 1.9;      ///< m, rear axle to front axle
  int counts_per_rev = 2048;   ///< quadrature counts per wheel revolution
  // Calibration (tools/calibrate_odometry).
  double encoder_scale = 1.0;    ///< indicated / true distance (see above), > 0
  double steering_offset = 0.0;  ///< rad, measured - true steering angle
  double gyro_bias = 0.0;        ///< rad/s, removed from the gyro
  HeadingSource heading_source = HeadingSource::Gyro;
  // Input checks.
  double gyro_timeout = 0.1;        ///< s, an older gyro sample is stale
  double steering_timeout = 0.1;    ///< s, an older steering sample is stale
  double max_wheel_speed = 8.0;     ///< m/s, a faster count change is implausible
  int max_consecutive_rejects = 5;  ///< then the new counts become the reference
  // Noise model (see above).
  double sigma_distance = 0.02;       ///< m/sqrt(m): slip random walk of the distance
  double sigma_gyro_rate = 0.0002;    ///< rad/sqrt(s): gyro white noise density (angle random walk)
  double sigma_gyro_bias = 0.001;     ///< rad/s: residual bias after calibration
  double sigma_steering = 0.005;      ///< rad: steering angle uncertainty
  double sigma_heading_per_m = 0.01;  ///< rad/sqrt(m): lateral slip of the kinematic models

  /// Distance of one count, m (with the calibrated scale).
  double metresPerCount() const;
  /// Throws std::invalid_argument naming the parameter and its value.
  void validate() const;
};

/// Reads a parameter file (all fields optional except none: absent = default; unknown keys
/// rejected; every bad value a DataFileError naming file, field and value). Validated.
OdometryParameters loadOdometryParameters(const std::string& path);
/// Same, from YAML text (`source` names it in errors).
OdometryParameters parseOdometryParameters(const std::string& text, const std::string& source);
/// YAML text of the parameters (what loadOdometryParameters reads back); `header` lines are
/// written as comments first.
std::string formatOdometryParameters(const OdometryParameters& p, const std::string& header = "");

struct OdometryState {
  double stamp = 0.0;                  ///< of the last integrated encoder message
  double x = 0.0, y = 0.0, yaw = 0.0;  ///< base_link in odom (yaw wrapped to (-pi, pi])
  double v = 0.0, yaw_rate = 0.0;      ///< body velocity over the last step
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< of (x, y, yaw)
  double var_v = 0.0, var_yaw_rate = 0.0;                ///< of (v, yaw_rate)
  double distance = 0.0;                                 ///< total |distance| travelled, m
  HeadingSource heading_used = HeadingSource::Gyro;      ///< source of the last step
};

struct OdometryStats {
  long encoder_messages = 0;
  long steps = 0;                             ///< integrated encoder steps
  long duplicates = 0;                        ///< same stamp as the last one
  long time_resets = 0;                       ///< stamp went backwards
  long rejected_jumps = 0;                    ///< implausible count changes
  long count_resets = 0;                      ///< reference taken after repeated rejections
  long gyro_stale_steps = 0;                  ///< steps where the gyro was wanted but stale
  long steering_stale_steps = 0;              ///< steps where the steering was wanted but stale
  long gyro_resets = 0, steering_resets = 0;  ///< their stamps went backwards
};

class OdometryModel {
 public:
  enum class EncoderResult { First, Integrated, Duplicate, TimeReset, Rejected, CountReset };

  /// Validates the parameters (std::invalid_argument).
  explicit OdometryModel(const OdometryParameters& params);

  /// Cumulative counts (forward positive) at `stamp`, s. Integrates the step on success.
  EncoderResult addEncoders(double stamp, std::int64_t left, std::int64_t right);
  /// Measured steering angle (rad, REP-103, left positive).
  void addSteering(double stamp, double angle);
  /// Gyro yaw rate (rad/s, body z).
  void addGyro(double stamp, double yaw_rate);

  /// Back to the odom origin with zero covariance; keeps the parameters and the statistics.
  void reset();

  const OdometryState& state() const { return state_; }
  const OdometryStats& stats() const { return stats_; }
  const OdometryParameters& params() const { return p_; }
  /// True when the gyro's latest sample is older than gyro_timeout at `stamp` (or absent).
  bool gyroStale(double stamp) const;
  bool steeringStale(double stamp) const;

 private:
  void integrate(double t0, double t1, double ds, double d_diff);

  OdometryParameters p_;
  OdometryState state_;
  OdometryStats stats_;
  bool have_counts_ = false;
  double last_enc_stamp_ = 0.0;
  std::int64_t last_left_ = 0, last_right_ = 0;
  int consecutive_rejects_ = 0;
  // Gyro samples (stamp, rate) not yet used, plus the latest one at or before the last
  // encoder stamp at the front (the fallback when an interval has none).
  std::deque<std::pair<double, double>> gyro_;
  bool have_steering_ = false;
  double steering_stamp_ = 0.0, steering_angle_ = 0.0;
};

}  // namespace orchard_drivers
