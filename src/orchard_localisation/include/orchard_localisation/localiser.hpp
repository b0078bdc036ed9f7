// The fault-tolerant localiser (SPEC.md section 3): the EKF (ekf.hpp) fed by the wheel
// encoders, steering, gyro, RTK-GPS and the laser row features (row_features.hpp); the
// residual generators (residuals.hpp) computed from the residual sets of the structural
// analysis for the usable sensors and the semantic state; hypothesis tests on every
// residual (hypothesis_tests.hpp); isolation from the fault signatures (isolation.hpp); and
// the supervisor automaton (supervisor.hpp) that excludes and re-includes sensors and
// chooses what is fused. ROS-free; the nodelet only converts messages.
//
// Time: every input carries its stamp (s, any consistent clock: sim time or bag time).
// Inputs are queued and processed in stamp order once they are older than the newest stamp
// seen minus `reorder_delay` (messages of different topics arrive out of order). An input
// stamped before the last processed stamp is late, and fused all the same: the filter keeps a
// history of its whole state (filter, tests, supervisor) over `history_length`, restores the
// state from just before the late stamp and processes everything since again with it
// (robot_localization's smooth_lagged_data). Only an input older than the history is stale:
// counted, not fused. Neither ever counts against a sensor. A stamp that jumps back by more
// than `time_jump_reset` (bag loop, simulator restart) resets the localiser.
//
// Variants (for the benchmark, the same filter and inputs):
//  - kSupervised:   the full method (residual tests, isolation, supervisor automaton);
//  - kUnsupervised: the EKF fusing every measurement it gets, no tests;
//  - kGated:        the EKF with a per-update Mahalanobis (NIS) gate only, as
//                   robot_localization offers; no residual tests, no exclusion.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "orchard_localisation/ekf.hpp"
#include "orchard_localisation/isolation.hpp"
#include "orchard_localisation/residual_generator.hpp"
#include "orchard_localisation/row_features.hpp"
#include "orchard_localisation/supervisor.hpp"
#include "orchard_map/orchard_map.hpp"

namespace orchard_localisation {

enum class FusionVariant { kSupervised, kUnsupervised, kGated };
std::string toString(FusionVariant v);
/// "supervised", "unsupervised", "gated"; throws std::invalid_argument otherwise.
FusionVariant fusionVariantFromString(const std::string& s);

/// Row-feature parameters for the orchard canopy (extension): group returns up to 1.5 m
/// from a row line (the foliage surface is at 1.1-1.4 m in the default orchard), a 0.3 m
/// RANSAC band (canopy returns spread in depth), and at least 3 m of row per line (one or
/// two trees at a row end do not define it). Measured with evaluate_localisation.
inline RowFeatureParams localiserRowParams() {
  RowFeatureParams p;
  p.group_distance = 1.5;
  p.ransac_threshold = 0.3;
  p.min_extent = 3.0;
  return p;
}

struct LocaliserConfig {
  EkfParameters ekf;
  RowFeatureParams rows = localiserRowParams();
  FusionVariant variant = FusionVariant::kSupervised;

  // Geometry (orchard_sim TractorParams / the URDF-less mounts of /tf_static).
  Pose2D laser_mount{1.9, 0.0, 0.0};        ///< laser in base_link (sim: front, 0.55 m up)
  Eigen::Vector2d gps_lever_arm{0.3, 0.0};  ///< antenna in base_link
  double wheel_radius = 0.42;               ///< m (nominal; encoder_scale calibrates it)
  double track_width = 1.3;                 ///< m, rear wheels (wheel-difference turn rate)
  int counts_per_rev = 2048;
  double encoder_scale = 1.0;    ///< calibration (orchard_drivers OdometryParameters)
  double steering_offset = 0.0;  ///< rad, calibration
  double gyro_bias = 0.0;        ///< rad/s, calibration (initial b_g)

  // Motion models (localisation_supervisor.yaml `motion_models`) with a source missing: the
  // speed or turn rate is taken as 0, and as an unknown constant of this sigma over the gap
  // (after a gap tau the distance sigma is unknown_speed_sigma x tau, the heading sigma
  // unknown_turn_rate_sigma x tau).
  double unknown_speed_sigma = 1.5;       ///< m/s: the treatment speed (TractorSpec)
  double unknown_turn_rate_sigma = 0.35;  ///< rad/s: 1.5 m/s on the 4.5 m minimum radius

  // Time handling.
  double reorder_delay = 0.05;  ///< s, inputs are processed at least this much behind the newest
  /// The processing delay adapts to the measured lateness of the inputs: lateness_margin x
  /// the envelope of the lateness (decaying over lateness_memory of stamp time), between
  /// reorder_delay and max_reorder_delay. Inputs later than that are re-filtered (below).
  double max_reorder_delay = 0.4;  ///< s
  double lateness_margin = 1.25;
  double lateness_memory = 30.0;  ///< s
  /// A late input whose re-filtering would re-process more than this is stale instead: a
  /// machine that cannot keep up would otherwise spend ever more time catching up.
  double max_replay = 1.0;  ///< s
  /// The processing does not run past the newest stamp of an odometry stream (gyro,
  /// steering, encoder) that delivered within max_wait of the newest input: a stream stalled
  /// on a loaded machine holds it, instead of being taken for silent by its data check. One
  /// silent longer is taken for silent (its data check decides, that much later).
  double max_wait = 2.0;  ///< s
  /// estimate() gives the pose ahead at the newest input stamp (the last speed and turn rate
  /// over the processing delay), not at the last processed one.
  bool extrapolate_output = true;
  /// Filter history for late inputs: snapshots of the state every history_interval of stamp
  /// time, kept for history_length behind the newest processed input (0 = no history: a late
  /// input is stale). The cost of a late input is the re-processing from its stamp.
  double history_length = 2.0;     ///< s
  double history_interval = 0.02;  ///< s
  double time_jump_reset = 1.0;    ///< s, a jump back by more resets the localiser
  /// ... once this many inputs in a row are that far behind (fewer, followed by a current
  /// one, are stragglers from a stall of the machine: stale, no reset).
  std::size_t time_jump_inputs = 20;
  double input_timeout = 0.2;  ///< s, a sensor silent this long is not used for prediction

  // Initialisation: from GPS (quality >= min_init_quality) once the tractor has moved
  // init_distance in a straight line (heading from the displacement), unless initialise()
  // is called first.
  int min_init_quality = 4;  ///< GGA quality: 4 RTK fixed (5 float is accepted as well)
  double init_distance = 3.0;

  // Gated variant: NIS gate per update (chi-square quantile, e.g. 99.9 % for 2 dof).
  double gate_nis = 13.8;

  // Measurement noise floors (extension): the row-line variances from the fit residuals
  // are optimistic for canopy returns (measured scatter of the offset 0.13 m, of the
  // heading 0.045 rad per scan and row in the summer orchard), and a GPS covariance below
  // the floor is raised to it.
  double row_lateral_sigma_floor = 0.13;   ///< m (canopy returns: measured scatter)
  double row_heading_sigma_floor = 0.045;  ///< rad (canopy returns: measured scatter)
  /// The row-line noise is estimated online per row class (rows planted alike) from the
  /// innovations (covariance matching), averaged over this time of stamp time and never below
  /// the floors above; 0 = the floors only. Other trees and canopies than those the floors were
  /// measured on then get their own noise.
  double row_noise_adapt_time = 10.0;  ///< s
  /// A row class not seen yet starts at this many times the floor sigmas: the floors were
  /// measured on the default orchard's canopies, and another canopy is noisier until shown
  /// otherwise (the estimate then converges within row_noise_adapt_time).
  double row_noise_prior_factor = 2.5;
  double gps_sigma_floor = 0.01;  ///< m
  /// GNSS errors are slow, not white (multipath, atmosphere; RTK float, DGPS, single point
  /// above all): the EKF carries them as a Gauss-Markov state b (ekf.hpp,
  /// EkfParameters::gnss_bias_time_constant). A fix's reported covariance (GST sigmas,
  /// floored at gps_sigma_floor) is split into the variance of b and white noise. Receivers
  /// do not report the split: the white variance per fix quality is measured from the
  /// differences of consecutive fixes against the odometry's displacement, averaged over
  /// gps_white_adapt_fixes fixes (0 = not measured), never below gps_white_sigma_floor;
  /// until then it is (1 - gps_bias_share) of the reported variance. A change of fix quality
  /// starts a new error process.
  double gps_bias_share = 0.9;
  double gps_white_adapt_fixes = 100.0;
  double gps_white_sigma_floor = 0.002;  ///< m (receiver noise of a few mm)
  /// Where the laser plane cuts the canopy (laser_height within a row's canopy_height), the
  /// returns come from the porous foliage, not the trunks: the fitted line lies
  /// row_canopy_depth_factor x canopy_radius nearer than the row line (mean measured on the
  /// simulated summer canopy: 0.65; the trunk-surface correction of row_features is replaced
  /// by it). 0 = no correction.
  double laser_height = 0.55;  ///< m above ground; the nodelet takes the laser mount's z from tf
  double row_canopy_depth_factor = 0.65;  ///< initial value when adapted (below)
  /// The depth is adapted online, per row class (rows planted alike), from lanes where both
  /// rows are fitted: the mapped row-to-row distance minus the measured one is twice the
  /// depth (summer foliage ~0.65, winter ~0.1); exponential average over this time constant
  /// (s of stamp time with paired scans); 0 = fixed at row_canopy_depth_factor.
  double row_canopy_adapt_time = 3.0;
  /// A row whose mapped end lies less than this ahead of the laser (in the driving
  /// direction) is seen only in part: its line fit is neither fused nor tested.
  double row_end_margin = 3.0;  ///< m
  /// Trees seen whole (row_features.hpp, TreeBearing; constraint m6) are fused as bearings
  /// to their mapped positions: the along-row position the row lines cannot give. Their
  /// variance adds (tree_position_sigma / range)^2 to the edge quantisation: the trees stand
  /// where the map puts them to within this (planting with RTK guidance: a few cm; trunks
  /// lean and canopies grow unevenly). false = neither fused nor tested.
  bool tree_bearings = true;
  double tree_position_sigma = 0.05;  ///< m

  // Data files (validated at load; errors name file, field and value).
  std::string constraint_model_file;  ///< config/tractor_model.yaml
  std::string supervisor_file;        ///< config/localisation_supervisor.yaml
  std::string residuals_file;         ///< config/residuals.yaml

  /// Throws std::invalid_argument naming the parameter and its value.
  void validate() const;
  /// m per encoder count: the wheel circumference over counts per revolution, calibrated.
  double metresPerCount() const;
};

/// One residual as published on /localisation/residuals. After the residuals of
/// config/residuals.yaml come the data checks, one per sensor ("<sensor>_data": value and
/// statistic = age of the last usable sample, s; threshold = its timeout).
struct ResidualReport {
  std::string name;
  double value = 0.0;      ///< normalised residual (or NIS) of the last sample
  double statistic = 0.0;  ///< test statistic (CUSUM g, GLR, chi-square CUSUM)
  double threshold = 0.0;  ///< alarm threshold of the statistic
  bool alarm = false;      ///< H1
  bool active = false;     ///< computed in the current mode / semantic state
};

struct LocaliserEstimate {
  bool valid = false;  ///< initialised and the supervisor gives at least a position
  double stamp = 0.0;
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();  ///< base_link in map: x, y, psi
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  double speed = 0.0, yaw_rate = 0.0;  ///< body velocity (encoders, gyro or steering)
  double var_speed = 0.0, var_yaw_rate = 0.0;
  double gyro_bias = 0.0;
  Eigen::Vector2d gnss_bias = Eigen::Vector2d::Zero();  ///< the EKF's GNSS error state (m)
  double encoder_scale = 0.0;          ///< the EKF's encoder scale error k_s (true = (1 + k_s) x)
  ModeGives gives = ModeGives::kNone;  ///< pose, position only, or nothing
  std::string motion_model = "none";   ///< of the last prediction (supervisor motion_models)
  double processing_delay = 0.0;       ///< s behind the newest input that is processed
  /// The filter's own pose at the last processed stamp (stamp/pose above: extrapolated to
  /// the newest input when LocaliserConfig::extrapolate_output).
  double filter_stamp = 0.0;
  Eigen::Vector3d filter_pose = Eigen::Vector3d::Zero();
};

/// Counters per input kind, for /diagnostics.
struct InputCounters {
  long received = 0, fused = 0, stale = 0, non_finite = 0, gated = 0, excluded = 0;
  long late = 0;  ///< came after later inputs had been processed: re-filtered, fused
  double max_lateness = 0.0, mean_lateness = 0.0;  ///< s behind the newest stamp at arrival
};

class ResidualModel;
struct VariantIsolability;

/// The vehicle's parameters the constraint equations read (wheelbase, track, metres per
/// count, antenna lever arm); the estimator's quantities left at zero.
EquationContext vehicleContext(const LocaliserConfig& c);

class Localiser {
 public:
  /// Loads and validates the data files (orchard_common::DataFileError) and the config
  /// (std::invalid_argument).
  Localiser(std::shared_ptr<const orchard_map::OrchardMap> map, const LocaliserConfig& config);
  ~Localiser();
  Localiser(Localiser&&) noexcept;
  Localiser& operator=(Localiser&&) noexcept;

  // Inputs. Non-finite values are counted and dropped.
  void addEncoders(double t, std::int64_t left_counts, std::int64_t right_counts);
  void addSteering(double t, double angle);  ///< measured front-wheel angle, rad, left +
  void addGyro(double t, double yaw_rate);   ///< rad/s, CCW +
  /// Antenna position in the map frame with its covariance; quality = GGA fix quality.
  void addGps(double t, const Eigen::Vector2d& antenna_map, const Eigen::Matrix2d& covariance,
              int quality);
  void addScan(double t, const LaserScan2D& scan);
  /// The semantic state (orchard_msgs/SemanticState names: open_field, headland, ...) the
  /// supervisor layers its automaton with, and whether the semantic supervisor trusts the
  /// row features (false: the row localiser is switched off).
  void setSemanticState(double t, const std::string& state, bool row_features_trusted = true);
  /// Whether the semantic supervisor's last word (processed so far) trusts the row features.
  bool rowFeaturesTrusted() const;
  /// Whether laser row lines are fused now: laser_rows valid, rows to see in the semantic
  /// state (the automaton's semantic_states) and trusted by the semantic supervisor.
  bool rowFeaturesFused() const;
  /// Processes everything queued up to `t` (or up to newest - reorder_delay by default).
  void flush(double t);

  /// Explicit initialisation (pose of base_link in map and its covariance).
  void initialise(double t, const Eigen::Vector3d& pose, const Eigen::Matrix3d& covariance);
  bool initialised() const;
  /// Why an operator's pose (/initialpose) must not re-initialise the filter now, or nullopt
  /// when it may: before the first initialisation, when the supervisor gives no position
  /// (lost), or while the tractor stands (|estimated speed| <= max_speed, m/s). A pose given
  /// while driving would teleport the estimate under a moving tractor.
  std::optional<std::string> initialPoseRefusal(double max_speed) const;

  LocaliserEstimate estimate() const;
  std::vector<ResidualReport> residuals() const;
  const Supervisor& supervisor() const;    ///< sensors, validity, mode, history
  const Diagnosis& lastDiagnosis() const;  ///< isolation of the current alarm pattern
  std::vector<RowFeature> lastRowFeatures() const;
  std::vector<TreeBearing> lastTreeBearings() const;       ///< of the last scan's fitted rows
  InputCounters counters(const std::string& input) const;  ///< encoder, steering, gyro, gps, laser
  /// How often the state was restored from the history for a late input.
  long refilterings() const;
  /// The white sigma per axis (m) of the fixes of this GGA quality, as measured
  /// (LocaliserConfig::gps_white_adapt_fixes); NaN before the first fix of that quality.
  double gpsWhiteSigma(int quality) const;
  /// How often a time jump back reset the localiser.
  long resets() const;
  const LocaliserConfig& config() const;
  /// The residual generators and the fault signature matrix in use (extension).
  const ResidualModel& residualModel() const;
  /// The residual set of the sensors usable now (not excluded, with data) in the current
  /// semantic state against the structure (isolabilityOf): the residuals that exist, and
  /// whether they isolate what all MSO sets of that model variant would. The set follows
  /// every exclusion and state change at the next decision; the comparison is computed once
  /// per variant.
  VariantIsolability residualSet() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace orchard_localisation
