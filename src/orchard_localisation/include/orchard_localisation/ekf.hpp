// Extended Kalman filter of the tractor pose (SPEC section 3, "Filter"), built on MRPT's
// Kalman filter framework (mrpt::bayes::CKalmanFilterCapable, in src/ekf.cpp only: this
// header does not include MRPT, the implementation is behind a pimpl).
//
// State x = [x, y, psi, b_g, b_e, b_n, k_s]: base_link (rear axle centre) in the map frame,
// heading psi CCW from east (REP-103, wrapped to (-pi, pi]), the gyro bias b_g (rad/s), the
// GNSS position error b = (b_e, b_n) (m, map frame) and the encoder scale error k_s (the
// true distance is (1 + k_s) times the encoder's). The extra states make the filter
// consistent with sensors whose errors are slow, not white:
//  - b_g: a 1 mrad/s residual bias turns into 3.4 deg of heading after one minute of
//    headland driving without row lines; GPS and row lines make it observable.
//  - b: a receiver's error at 10 Hz is dominated by slow multipath and atmosphere, not by
//    white noise: fused as white, one slow error is counted hundreds of times and the
//    filter follows it with a covariance that claims centimetres. b is a first-order
//    Gauss-Markov process, b' = exp(-dt/tau) b + w, stationary sigma from the fix (set by
//    setGnssErrorModel per fix: a share of the reported variance), tau =
//    gnss_bias_time_constant. A change of fix quality starts a new, independent process
//    (the receiver's solution changed). The row lines make the cross-row part of b
//    observable: a slow GPS drift is estimated against the map instead of followed.
//  - k_s: the tyre rolling radius changes with load, pressure and wear (a few per cent);
//    a random walk of encoder_scale_walk around 0 with prior encoder_scale_sigma. GPS
//    along the track makes it observable, so a wrong scale is estimated, not averaged.
//
// Prediction (c1, c2, c4, c5): the input is u = [ds, dpsi] for the step dt, ds = v dt from
// the wheel encoders (times 1 + k_s; a speed from another source, e.g. GNSS velocity, is
// taken as it is) and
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
//   var(b)   += sigma_b^2 (1 - exp(-2 dt / tau)) per axis
//   var(k_s) += encoder_scale_walk^2 dt
// (the same forms as orchard_drivers::OdometryModel).
//
// Updates (all return the innovation nu, its covariance S = H P H' + R and the normalised
// innovation squared NIS = nu' S^-1 nu, so the supervisor can gate and build residuals):
//   - GPS: antenna position in the map frame, h = [x, y] + A(psi) l + b, l = lever arm in
//     base_link (the simulated antenna is at (0.3, 0)), with the white share of the fix's
//     covariance;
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
  /// s, correlation time of the GNSS error: multipath and atmospheric errors of a moving
  /// receiver decorrelate over tens of seconds (the literature gives 10-100 s); a value in
  /// that range, not measured on this receiver.
  double gnss_bias_time_constant = 30.0;
  /// Encoder scale error k_s: prior sigma (tyre rolling radius: load, pressure and wear move
  /// it by 1-3 %) and random walk (rad/s-like units: 1/sqrt(s); 2e-4 gives 1.2 % per hour).
  double encoder_scale_sigma = 0.02;
  double encoder_scale_walk = 0.0002;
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
  static constexpr int kStateSize = 7;
  using StateVector = Eigen::Matrix<double, kStateSize, 1>;
  using StateMatrix = Eigen::Matrix<double, kStateSize, kStateSize>;
  /// Indices of the state.
  enum Index { kX = 0, kY = 1, kPsi = 2, kGyroBias = 3, kGnssE = 4, kGnssN = 5, kScale = 6 };

  explicit LocalisationEkf(const EkfParameters& params = EkfParameters());
  ~LocalisationEkf();
  LocalisationEkf(const LocalisationEkf& other);
  LocalisationEkf& operator=(const LocalisationEkf& other);
  LocalisationEkf(LocalisationEkf&&) noexcept;
  LocalisationEkf& operator=(LocalisationEkf&&) noexcept;

  /// Sets the pose [x, y, psi] with its 3x3 covariance and the gyro bias with its standard
  /// deviation; the GNSS error starts at 0 with the current model's sigma
  /// (setGnssErrorModel), the encoder scale error at `encoder_scale` (0: the calibration
  /// holds) with its sigma (<= 0: encoder_scale_sigma), all uncorrelated. Throws
  /// std::invalid_argument on non-finite values or a covariance that is not symmetric
  /// positive definite (or bias_sigma <= 0).
  void reset(const Eigen::Vector3d& pose, const Eigen::Matrix3d& covariance, double gyro_bias = 0.0,
             double gyro_bias_sigma = 0.002, double encoder_scale = 0.0,
             double encoder_scale_sigma = 0.0);

  /// The GNSS error process of the fixes from now on: stationary sigma (m, per axis) of its
  /// slow part. new_process: the receiver's solution changed (fix quality): b restarts at 0
  /// with variance sigma^2, uncorrelated with the rest. Otherwise a larger sigma adds its
  /// extra variance, a smaller one is reached by the Gauss-Markov decay. sigma <= 0 or
  /// non-finite: ignored.
  void setGnssErrorModel(double sigma, bool new_process);

  /// Gyro input model: travels v dt with yaw rate gyro_yaw_rate - b_g. dt == 0 is a no-op
  /// (Ok), dt < 0 InvalidCovariance, non-finite input NonFinite. encoder_speed: v is the
  /// encoders' (scaled by 1 + k_s), otherwise taken as it is.
  EkfStatus predictWithGyro(double dt, double v, double gyro_yaw_rate, bool encoder_speed = true);
  /// Steering model (c1, c3): yaw rate v tan(alpha) / L.
  EkfStatus predictWithSteering(double dt, double v, double steering_angle,
                                bool encoder_speed = true);
  /// Rate input model: travels v dt with yaw rate `yaw_rate` (no bias state), var_v and
  /// var_rate being power spectral densities ((m/s)^2 s, (rad/s)^2 s) of white errors of the
  /// speed and the rate: the wheel-difference turn rate, or a source that is missing (speed
  /// or rate 0 with the process noise of what it could be). Distance noise as above.
  EkfStatus predictWithRates(double dt, double v, double var_v, double yaw_rate, double var_rate,
                             bool encoder_speed = true);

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
  /// Bearing of a mapped landmark (map frame) seen by a sensor mounted at `mount` = (x, y,
  /// yaw) on base_link, measured in the sensor frame (rad), with its variance: h(x) =
  /// atan2 of the landmark from the sensor's position minus psi and the mount's yaw.
  EkfUpdateResult updateBearing(const Eigen::Vector2d& landmark, const Eigen::Vector3d& mount,
                                double bearing, double variance,
                                double nis_gate = std::numeric_limits<double>::infinity());
  /// Direct heading measurement.
  EkfUpdateResult updateHeading(double psi, double variance,
                                double nis_gate = std::numeric_limits<double>::infinity());

  bool initialised() const;
  StateVector state() const;       ///< [x, y, psi, b_g, b_e, b_n, k_s]
  StateMatrix covariance() const;  ///< of the state
  Eigen::Vector3d pose() const;    ///< [x, y, psi]
  Eigen::Matrix3d poseCovariance() const;
  double gyroBias() const;
  Eigen::Vector2d gnssBias() const;  ///< b (map frame, m)
  double encoderScale() const;       ///< k_s
  const EkfParameters& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace orchard_localisation
