// Extended Kalman filter of the tractor pose (SPEC section 3, "Filter"), built on MRPT's
// Kalman filter framework (mrpt::bayes::CKalmanFilterCapable, in src/ekf.cpp only: this
// header does not include MRPT, the implementation is behind a pimpl).
//
// State x = [x, y, psi, b_g]: base_link (rear axle centre) in the map frame, heading psi CCW
// from east (REP-103, wrapped to (-pi, pi]), and the gyro bias b_g (rad/s). The bias is in
// the state because it pays: a 1 mrad/s residual bias turns into 0.06 rad (3.4 deg) of
// heading after one minute of headland driving without row lines, and the GPS/row-line
// updates make it observable while they are there (the heading they give drifts with it).
//
// Prediction (c1, c2, c4, c5): the input is u = [ds, dpsi] for the step dt, ds = v dt from
// the wheel encoders and
//   - gyro model (standard):   dpsi = (omega_gyro - b_g) dt, the bias taken from the state;
//   - steering model (c3 fallback, SPEC's u = [v, alpha]): dpsi = ds tan(alpha) / L;
//     b_g does not enter (it only random-walks).
// The pose moves exactly along the arc (chord length ds sin(dpsi/2)/(dpsi/2) at the mid
// heading psi + dpsi/2), so a circle driven at constant v and rate is reproduced exactly.
// Process noise (white, Gaussian), mapped through the input Jacobian G = df/du:
//   var(ds)   = sigma_distance^2 |ds|
//   var(dpsi) = gyro:     gyro_noise_density^2 dt
//               steering: (sigma_steering sec^2(alpha) |ds| / L)^2 + sigma_heading_per_m^2 |ds|
//   var(b_g) += gyro_bias_walk^2 dt
// (the same forms as orchard_drivers::OdometryModel).
//
// Updates (all return the innovation nu, its covariance S = H P H' + R and the normalised
// innovation squared NIS = nu' S^-1 nu, so the supervisor can gate and build residuals):
//   - GPS: antenna position in the map frame, h = [x, y] + A(psi) l, l = lever arm in
//     base_link (the simulated antenna is at (0.3, 0));
//   - row line: a mapped row line (point p0, direction d; the direction is used as given,
//     orient it along the driving direction), h = [n . (p - p0), wrap(psi - atan2(d))],
//     n = d rotated +90 deg (left normal): the signed distance of base_link from the line
//     (positive when base_link is left of the line seen along d) and the heading relative
//     to the line direction. The angle of the line seen in the tractor frame (what a laser
//     line fit gives) is the negative of the second component;
//   - heading: a direct psi measurement (compass / HDT).
// Angle components are wrapped everywhere (innovations, state). A non-finite measurement,
// covariance or input, or a covariance that is not symmetric positive definite, is
// rejected (status returned, nothing fused); an optional NIS gate rejects an update too
// (the innovation, S and NIS are still returned). The state covariance is symmetrised after
// every step and stays positive definite. Time comes only from the arguments.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>

namespace orchard_localisation {

struct EkfParameters {
  double wheelbase = 1.9;              ///< m, L of the steering model (orchard_sim tractor)
  double sigma_distance = 0.02;        ///< m/sqrt(m): var(ds) = sigma^2 |ds|
  double gyro_noise_density = 0.0002;  ///< rad/sqrt(s): 2 mrad/s white at 100 Hz (0.002 sqrt(0.01))
  double gyro_bias_walk = 0.0001;      ///< rad/s/sqrt(s): bias random walk
  double sigma_steering = 0.005;       ///< rad, steering angle uncertainty
  double sigma_heading_per_m = 0.01;   ///< rad/sqrt(m), lateral slip of the steering model
  /// Throws std::invalid_argument naming the parameter and its value.
  void validate() const;
};

enum class EkfStatus {
  Ok,                 ///< fused (update) or propagated (prediction)
  NotInitialised,     ///< reset() was never called
  NonFinite,          ///< NaN/Inf in a measurement, covariance or input: nothing done
  InvalidCovariance,  ///< covariance not symmetric positive definite / bad dt or line
  Gated,              ///< NIS above the gate given: not fused
};

std::string toString(EkfStatus s);

struct EkfUpdateResult {
  EkfStatus status = EkfStatus::NotInitialised;
  Eigen::VectorXd innovation;  ///< z - h(x) (angles wrapped), before the update
  Eigen::MatrixXd S;           ///< innovation covariance H P H' + R
  double nis = std::numeric_limits<double>::quiet_NaN();  ///< nu' S^-1 nu
  bool fused() const { return status == EkfStatus::Ok; }
};

class LocalisationEkf {
 public:
  using Vector4 = Eigen::Vector4d;
  using Matrix4 = Eigen::Matrix4d;

  explicit LocalisationEkf(const EkfParameters& params = EkfParameters());
  ~LocalisationEkf();
  LocalisationEkf(const LocalisationEkf& other);
  LocalisationEkf& operator=(const LocalisationEkf& other);
  LocalisationEkf(LocalisationEkf&&) noexcept;
  LocalisationEkf& operator=(LocalisationEkf&&) noexcept;

  /// Sets the pose [x, y, psi] with its 3x3 covariance and the gyro bias with its standard
  /// deviation. Throws std::invalid_argument on non-finite values or a covariance that is
  /// not symmetric positive definite (or bias_sigma <= 0).
  void reset(const Eigen::Vector3d& pose, const Eigen::Matrix3d& covariance, double gyro_bias = 0.0,
             double gyro_bias_sigma = 0.002);

  /// Gyro input model: travels v dt with yaw rate gyro_yaw_rate - b_g. dt == 0 is a no-op
  /// (Ok), dt < 0 InvalidCovariance, non-finite input NonFinite.
  EkfStatus predictWithGyro(double dt, double v, double gyro_yaw_rate);
  /// Steering model (c1, c3): yaw rate v tan(alpha) / L.
  EkfStatus predictWithSteering(double dt, double v, double steering_angle);
  /// Rate input model: travels v dt with yaw rate `yaw_rate` (no bias state), var_v and
  /// var_rate being power spectral densities ((m/s)^2 s, (rad/s)^2 s) of white errors of the
  /// speed and the rate: the wheel-difference turn rate, or a source that is missing (speed
  /// or rate 0 with the process noise of what it could be). Distance noise as above.
  EkfStatus predictWithRates(double dt, double v, double var_v, double yaw_rate, double var_rate);

  /// GPS antenna position (map frame) with its 2x2 covariance; lever_arm = antenna in
  /// base_link (x forward, y left). nis_gate: not fused when NIS > gate.
  EkfUpdateResult updateGps(const Eigen::Vector2d& antenna_position,
                            const Eigen::Matrix2d& covariance,
                            const Eigen::Vector2d& lever_arm = Eigen::Vector2d(0.3, 0.0),
                            double nis_gate = std::numeric_limits<double>::infinity());
  /// Row line: mapped line (point, direction, non-zero), measured signed offset of base_link
  /// from it and measured heading relative to the line direction (see the header comment),
  /// with their variances (independent).
  EkfUpdateResult updateRowLine(const Eigen::Vector2d& line_point,
                                const Eigen::Vector2d& line_direction, double lateral_offset,
                                double relative_heading, double var_offset, double var_heading,
                                double nis_gate = std::numeric_limits<double>::infinity());
  /// Direct heading measurement.
  EkfUpdateResult updateHeading(double psi, double variance,
                                double nis_gate = std::numeric_limits<double>::infinity());

  bool initialised() const;
  Vector4 state() const;         ///< [x, y, psi, b_g]
  Matrix4 covariance() const;    ///< of the state
  Eigen::Vector3d pose() const;  ///< [x, y, psi]
  Eigen::Matrix3d poseCovariance() const;
  double gyroBias() const;
  const EkfParameters& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace orchard_localisation
