// Calibration of the odometry before a mission against RTK-GPS (SPEC section 3: m1 encoder
// scale, m2 steering offset, m4 gyro bias), from time series of a drive. ROS-free; every
// estimate is a linear least-squares solution (Eigen's QR) with its standard error.
//
// Method (all positions in a local metric frame, x east, y north):
// 1. GPS: only RTK-fixed fixes (quality 4). Antenna -> base_link with the lever arm l (the
//    antenna in base_link): p_base = p_antenna - R(yaw) l, yaw from the direction of the base
//    track (two passes: antenna track first, then the corrected base track).
// 2. Chains of fixes without gaps (> max_gps_gap) are cut into contiguous windows of
//    `window` seconds. Per window: GPS chord (base), encoder distance (mean of the two wheels,
//    nominal radius, interpolated cumulative counts), mean gyro. Consecutive windows give the
//    GPS yaw rate (change of chord direction / time between the window centres: a chord's
//    direction is the tangent at its middle for a constant curvature) and the mean gyro over
//    the same span.
// 3. Straight: a window whose GPS yaw rates to both neighbours are below straight_rate.
//    encoder_scale: LS of  d_enc = k d_gps  over the straight moving windows (slip is thereby
//    part of the scale: what odometry needs). Also reported: the whole-run ratio of encoder
//    distance to GPS track length (all moving windows, chords corrected to arcs).
// 4. gyro_bias: if the tractor stood still for >= min_stationary_time (encoder counts not
//    changing), LS of gyro_i = b over those samples; otherwise LS of
//    mean_gyro - gps_yaw_rate = b over the straight pairs of windows (their sum telescopes to
//    the heading change of the whole straight stretch, so the GPS noise enters once per
//    stretch, not once per pair).
// 5. steering_offset: from rho = v tan(theta_meas - o) / L with rho = gyro - b and v the
//    encoder speed / k, linearised in o (tan(theta - o) = tan(theta) - o sec^2(theta)):
//    LS of  sec^2(theta_i) o = tan(theta_i) - rho_i L / v_i  over gyro samples while moving
//    with |theta_meas| < max_steering (kinematic model valid, lateral slip negligible).
//    Its standard error includes the propagated error of b (do = db L / v). A second,
//    gyro-independent estimate (reported, not used) takes the GPS yaw rate of the window
//    pairs instead of the gyro: the cross-check for a gyro with a scale error.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "orchard_drivers/odometry_model.hpp"

namespace orchard_drivers {

struct EncoderSample {
  double t;
  std::int64_t left, right;
};
struct ScalarSample {
  double t;
  double value;
};
struct GpsSample {
  double t;
  double x, y;  ///< antenna, local metric frame (east, north), m
  int quality;  ///< GGA quality; only 4 (RTK fixed) is used
};

struct CalibrationInput {
  std::vector<EncoderSample> encoders;
  std::vector<ScalarSample> steering;  ///< rad
  std::vector<ScalarSample> gyro;      ///< rad/s
  std::vector<GpsSample> gps;
  Eigen::Vector2d lever_arm{0.0, 0.0};  ///< antenna in base_link (x forward, y left), m
};

struct CalibrationOptions {
  double window = 1.0;               ///< s, GPS window length
  double max_gps_gap = 0.25;         ///< s, a longer gap between RTK fixes cuts a chain
  double max_encoder_gap = 0.25;     ///< s, encoder interpolation
  double min_speed = 0.3;            ///< m/s, moving
  double straight_rate = 0.02;       ///< rad/s, |GPS yaw rate| of a straight window
  double stationary_speed = 0.01;    ///< m/s, standing still (encoders)
  double min_stationary_time = 2.0;  ///< s, enough standing still to take the bias from it
  double max_steering = 0.15;        ///< rad, |theta| used for the steering offset
  int min_windows = 10;              ///< straight windows needed for the scale
};

struct Estimate {
  double value = 0.0;
  double std_error = 0.0;
  long samples = 0;    ///< rows of the least-squares problem
  std::string method;  ///< how it was obtained (for the report)
};

struct CalibrationResult {
  Estimate encoder_scale, steering_offset, gyro_bias;
  Estimate steering_offset_gps;   ///< cross-check from the GPS yaw rate (samples 0: none)
  double scale_whole_run = 0.0;   ///< encoder distance / GPS track length, all moving windows
  double gps_track_length = 0.0;  ///< m, base track length over the moving windows
  double duration = 0.0;          ///< s, span of the encoder data
  long rtk_fixes = 0, other_fixes = 0;
  long straight_windows = 0, windows = 0;
  OdometryParameters params;  ///< the nominal parameters with the three estimates
};

/// Throws std::runtime_error with a clear message when the data cannot give an estimate
/// (no RTK-fixed fixes, no encoder data, too few straight windows, ...).
CalibrationResult calibrateOdometry(const CalibrationInput& in, const OdometryParameters& nominal,
                                    const CalibrationOptions& opt = CalibrationOptions{});

/// Parameter YAML (loadOdometryParameters reads it) with a `calibration:` report section.
std::string formatCalibration(const CalibrationResult& r, const std::string& source);

}  // namespace orchard_drivers
