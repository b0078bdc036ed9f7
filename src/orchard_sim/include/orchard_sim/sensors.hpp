// Sensor models of the simulated tractor, each producing what the real instrument (or its
// driver) gives, at its real rate, with realistic noise and the scripted faults applied.
// ROS-free; all randomness from the Rng passed in, so a run is deterministic for a seed.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "orchard_sim/scenario.hpp"
#include "orchard_sim/tractor.hpp"
#include "orchard_sim/world.hpp"

namespace orchard_sim {

/// Rigid mount of a sensor on base_link.
struct Mount {
  Eigen::Vector3d xyz{0.0, 0.0, 0.0};
  double roll = 0.0, pitch = 0.0, yaw = 0.0;
};

// ---------------------------------------------------------------- SICK LMS-200
struct LaserParams {
  double rate = 37.5;           ///< Hz (LMS-200: 75 Hz at 1 deg, 37.5 Hz interlaced 0.5 deg)
  double resolution_deg = 0.5;  ///< 0.5 or 1.0
  double max_range = 8.0;       ///< m (the chapter's 8 m / mm mode)
  double range_sigma = 0.015;   ///< m, 1 sigma (datasheet: +-15 mm systematic... typical)
  Mount mount{{1.9, 0.0, 0.55}, 0.0, 0.0, 0.0};  ///< at the front of the tractor
};

struct LaserScanData {
  double stamp = 0.0;              ///< time of the first beam
  double angle_min = -M_PI / 2.0;  ///< rad, beam 0 (right), CCW
  double angle_increment = 0.0;
  double scan_time = 0.0;             ///< 1 / rate
  std::vector<float> ranges;          ///< m; +Inf = no return within max_range (REP-117)
  std::vector<std::uint16_t> raw_mm;  ///< what the LMS-200 sends in mm mode (see below)
};

/// LMS-200 8 m / mm mode code for "measured value > maximum value", i.e. no return within
/// range (0x1FF7 = 8183; REP-117 drivers map it to +Inf). 8191 (0x1FFF) is "measured value
/// not valid" and 8186..8190 are other error codes (NaN); valid distances are 0..8182 mm.
constexpr std::uint16_t kLms200NoReturnMm = 0x1FF7;

/// Casts the fan from the mount at the tractor pose; applies `laser` blackout faults.
LaserScanData simulateLaser(const World& world, const TractorState& truth, const LaserParams& p,
                            const Scenario& scenario, Rng& rng);

// ---------------------------------------------------------------- stereo camera
struct StereoParams {
  double rate = 10.0;           ///< Hz
  int width = 80, height = 60;  ///< rays per frame: every 8th pixel of a 640x480 camera
  double hfov_deg = 70.0;       ///< horizontal field of view
  double vfov_deg = 52.0;
  double focal_px = 457.0;                       ///< of the full 640 px image, for the noise model
  double baseline = 0.12;                        ///< m
  double disparity_sigma_px = 0.25;              ///< depth sigma = z^2 * sigma_d / (f * B)
  double max_range = 15.0;                       ///< m
  Mount mount{{1.7, 0.0, 1.6}, 0.0, 0.35, 0.0};  ///< looking ahead and down (pitch > 0 = down)
};

struct PointCloudData {
  double stamp = 0.0;
  std::vector<Eigen::Vector3f> points;  ///< stereo_link frame (x forward, y left, z up)
};

PointCloudData simulateStereo(const World& world, const TractorState& truth, const StereoParams& p,
                              const Scenario& scenario, Rng& rng);

// ---------------------------------------------------------------- RTK-GPS
struct GpsParams {
  double rate = 10.0;                           ///< Hz
  Mount mount{{0.3, 0.0, 2.6}, 0.0, 0.0, 0.0};  ///< antenna on the cab roof
  int satellites_in_view = 14;                  ///< open sky
  // 1-sigma horizontal errors per fix quality (m): RTK fixed, RTK float, DGPS, single.
  double sigma_rtk_fixed = 0.02;
  double sigma_rtk_float = 0.25;
  double sigma_dgps = 0.7;
  double sigma_single = 2.5;
  double error_correlation_time = 20.0;  ///< s, Gauss-Markov error process
  // Unscripted artifacts (the chapter: jumps and freezes when leaving foliage shadow).
  double artifact_rate_per_exit = 0.3;  ///< probability of an artifact when leaving canopy
  double jump_magnitude = 0.8;          ///< m, typical jump
  double freeze_duration = 1.5;         ///< s
  double altitude = 30.0;               ///< m above the WGS84 ellipsoid at the map origin
  double geoid_separation = 39.0;       ///< m (GGA field 11), DK
};

/// quality 0 (no fix, deep shade): valid stays true (the receiver still sends GGA), but the
/// position is only the last solution held, meaningless; sigma_* are NaN (empty GST fields).
struct GpsFixData {
  double stamp = 0.0;
  bool valid = false;         ///< false: no output at all (dropout)
  Point2 position{0.0, 0.0};  ///< antenna, map frame
  double altitude = 0.0;      ///< above the ellipsoid
  int quality = 0;            ///< GGA quality: 0,1,2,4,5
  int satellites = 0;
  double hdop = 99.0;
  double sigma_east = 0.0, sigma_north = 0.0, sigma_up = 0.0;  ///< what a GST would report
};

class GpsModel {
 public:
  GpsModel(const GpsParams& p, std::uint64_t seed);
  /// Fix at the truth pose (antenna from the mount) with the sky visibility there (0..1,
  /// World::skyVisibility at the antenna); scripted gps faults applied.
  GpsFixData sample(const TractorState& truth, double sky_visibility, const Scenario& scenario);
  const GpsParams& params() const { return p_; }

 private:
  GpsParams p_;
  Rng rng_;
  Eigen::Vector2d error_{0.0, 0.0};  ///< unit-variance Gauss-Markov state (x sigma = error)
  double error_up_ = 0.0;            ///< same, vertical
  double last_t_ = -1.0;
  double last_visibility_ = 1.0;
  double artifact_until_ = -1.0;
  double artifact_start_ = -1.0;
  Eigen::Vector2d jump_{0.0, 0.0};
  GpsFixData frozen_;
  bool freezing_ = false;
  bool in_shadow_ = false;     ///< armed for an exit artifact (visibility went low)
  int rank_ = -1;              ///< fix quality rank 0 none .. 4 RTK fixed; -1 before the first fix
  double upgrade_since_ = -1;  ///< when a better quality became achievable (-1: not)
  double fixed_dwell_ = 0.0;   ///< drawn RTK float -> fixed re-acquisition time, s
  int sat_jitter_ = 0;         ///< slowly varying +-1 on the satellite count
  Point2 held_position_{0.0, 0.0};  ///< last solution (quality 0 repeats it)
  GpsFixData last_fix_;             ///< last published fix (valid = false: none yet)
  double script_freeze_start_ = std::numeric_limits<double>::quiet_NaN();  ///< of the freeze held
  GpsFixData script_frozen_;
};

// ---------------------------------------------------------------- odometry sensors
struct OdometryParams {
  double encoder_rate = 50.0;         ///< Hz
  int encoder_counts_per_rev = 2048;  ///< quadrature counts per wheel revolution
  double steering_rate = 50.0;        ///< Hz
  double steering_sigma = 0.003;      ///< rad
  double steering_offset = 0.0;       ///< rad, calibration offset of the transducer
  double gyro_rate = 100.0;           ///< Hz
  double gyro_sigma = 0.002;          ///< rad/s white noise
  double gyro_bias = 0.001;           ///< rad/s constant part
  double gyro_bias_walk = 0.0001;     ///< rad/s/sqrt(s) random walk
  Mount imu_mount{{0.5, 0.0, 1.0}, 0.0, 0.0, 0.0};
};

struct EncoderData {
  double stamp;
  std::int64_t left, right;
};
struct SteeringData {
  double stamp;
  double angle;
  bool valid;
};
struct GyroData {
  double stamp;
  double yaw_rate;
  bool valid;
};

class OdometrySensors {
 public:
  OdometrySensors(const OdometryParams& p, std::uint64_t seed);
  /// Encoder counts from the integrated wheel angles (encoder faults: scale, freeze, dropout
  /// -> valid=false means publish nothing).
  bool encoders(const TractorState& truth, const Scenario& s, EncoderData& out);
  bool steering(const TractorState& truth, const Scenario& s, SteeringData& out);
  bool gyro(const TractorState& truth, const Scenario& s, GyroData& out);

 private:
  OdometryParams p_;
  Rng rng_;
  double gyro_walk_ = 0.0;
  double last_gyro_t_ = -1.0;
  EncoderData last_enc_{0.0, 0, 0};
  double enc_left_offset_ = 0.0, enc_right_offset_ = 0.0;  ///< reported - true wheel angle
  double last_left_angle_ = 0.0, last_right_angle_ = 0.0;
  bool enc_started_ = false;
  SteeringData last_steer_{0.0, 0.0, false};
  GyroData last_gyro_{0.0, 0.0, false};
};

}  // namespace orchard_sim
