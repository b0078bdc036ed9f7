// Thin nodelet of the fault-tolerant localiser (orchard_localisation::Localiser): converts
// the sensor messages into the core's inputs and its estimate, residuals and supervisor
// state into messages. No maths here beyond frame bookkeeping (tf composition).
//
// Subscribes: wheel/ticks, steering/angle, imu/data, gps/fix (+ gps/status for the fix
// quality), scan, semantic/state. Publishes: localisation/odometry (nav_msgs/Odometry of
// base_link in map, with covariance), localisation/supervisor, localisation/residuals,
// localisation/row_lines (markers), map -> odom on /tf, /diagnostics.
// Parameters: see the README table "orchard_localisation/Localiser".
#include <diagnostic_updater/diagnostic_updater.h>

#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <orchard_msgs/GnssStatus.h>
#include <orchard_msgs/LocalisationSupervisorState.h>
#include <orchard_msgs/Residuals.h>
#include <orchard_msgs/SemanticState.h>
#include <orchard_msgs/SteeringAngle.h>
#include <orchard_msgs/WheelTicks.h>
#include <ros/callback_queue.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/NavSatFix.h>
#include <std_msgs/Header.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2/LinearMath/Transform.h>
#include <tf2/utils.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <optional>
#include <pluginlib/class_list_macros.hpp>
#include <sstream>

#include "orchard_common/data_file.hpp"
#include "orchard_drivers/odometry_model.hpp"
#include "orchard_localisation/fix_quality_pairing.hpp"
#include "orchard_localisation/localiser.hpp"
#include "orchard_localisation/residuals.hpp"
#include "orchard_map/orchard_map.hpp"

namespace orchard_localisation {

namespace {

std::string semanticName(int state) {
  return state >= 1 && state <= orchard_map::kNumLabels
             ? orchard_map::labelName(static_cast<orchard_map::Label>(state))
             : std::string();
}

}  // namespace

class LocaliserNodelet : public nodelet::Nodelet {
 public:
  ~LocaliserNodelet() override {
    if (heartbeat_spinner_) heartbeat_spinner_->stop();
  }
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    nh_ = nh;
    pnh.param<std::string>("map_frame", map_frame_, "map");
    pnh.param<std::string>("odom_frame", odom_frame_, "odom");
    pnh.param<std::string>("base_frame", base_frame_, "base_link");
    pnh.param("publish_tf", publish_tf_, true);
    pnh.param("publish_rate", publish_rate_, 50.0);
    pnh.param("state_rate", state_rate_, 10.0);
    pnh.param("transform_tolerance", transform_tolerance_, 0.1);
    pnh.param("mount_timeout", mount_timeout_, 3.0);
    pnh.param("use_semantic_state", use_semantic_, true);
    pnh.param<std::string>("laser_frame", laser_frame_, "laser");
    pnh.param<std::string>("gps_frame", gps_frame_, "gps_antenna");
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("orchard_localisation");
    updater_->add("localiser", this, &LocaliserNodelet::diagnose);
    diag_timer_ = nh.createWallTimer(
        ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
    try {
      configure(pnh);
    } catch (const std::exception& e) {
      error_ = e.what();
      failed_ = true;
      NODELET_ERROR_STREAM("localiser not started: " << error_);
      return;
    }
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>(ros::Duration(10.0));
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);
    tf_broadcaster_ = std::make_unique<tf2_ros::TransformBroadcaster>();
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("localisation/odometry", 50);
    state_pub_ = nh.advertise<orchard_msgs::LocalisationSupervisorState>("localisation/supervisor",
                                                                         10, true);
    residual_pub_ = nh.advertise<orchard_msgs::Residuals>("localisation/residuals", 20);
    rows_pub_ = nh.advertise<visualization_msgs::MarkerArray>("localisation/row_lines", 5);
    // The mounts come from /tf_static; the localiser starts when they are known (or, after
    // ~mount_timeout, with the parameters' values).
    mount_timer_ = nh.createWallTimer(ros::WallDuration(0.1), &LocaliserNodelet::tryStart, this);
    startHeartbeat(nh, pnh);
    started_wall_ = ros::WallTime::now();
  }

 private:
  void configure(ros::NodeHandle& pnh) {
    std::string map_file;
    if (!pnh.getParam("map_file", map_file) || map_file.empty())
      throw std::invalid_argument("parameter ~map_file is not set (path to a map YAML file)");
    map_ = std::make_shared<const orchard_map::OrchardMap>(
        orchard_map::OrchardMap::loadFile(map_file));
    const std::string config = ros::package::getPath("orchard_localisation") + "/config/";
    pnh.param<std::string>("constraint_model", config_.constraint_model_file,
                           config + "tractor_model.yaml");
    pnh.param<std::string>("supervisor", config_.supervisor_file,
                           config + "localisation_supervisor.yaml");
    pnh.param<std::string>("residuals", config_.residuals_file, config + "residuals.yaml");
    std::string variant;
    pnh.param<std::string>("variant", variant, "supervised");
    config_.variant = fusionVariantFromString(variant);
    std::string calibration;
    pnh.param<std::string>("odometry_calibration", calibration, "");
    if (!calibration.empty()) {
      const orchard_drivers::OdometryParameters p =
          orchard_drivers::loadOdometryParameters(calibration);
      config_.wheel_radius = p.wheel_radius;
      config_.track_width = p.track_width;
      config_.counts_per_rev = p.counts_per_rev;
      config_.encoder_scale = p.encoder_scale;
      config_.steering_offset = p.steering_offset;
      config_.gyro_bias = p.gyro_bias;
      config_.ekf.wheelbase = p.wheelbase;
    }
    std::vector<double> v;
    if (pnh.getParam("laser_mount", v)) {
      if (v.size() != 3) throw std::invalid_argument("parameter ~laser_mount must be [x, y, yaw]");
      config_.laser_mount = {v[0], v[1], v[2]};
    }
    if (pnh.getParam("gps_lever_arm", v)) {
      if (v.size() != 2) throw std::invalid_argument("parameter ~gps_lever_arm must be [x, y]");
      config_.gps_lever_arm = {v[0], v[1]};
    }
    pnh.param("reorder_delay", config_.reorder_delay, config_.reorder_delay);
    pnh.param("history_length", config_.history_length, config_.history_length);
    pnh.param("max_reorder_delay", config_.max_reorder_delay, config_.max_reorder_delay);
    pnh.param("lateness_margin", config_.lateness_margin, config_.lateness_margin);
    pnh.param("lateness_memory", config_.lateness_memory, config_.lateness_memory);
    pnh.param("max_replay", config_.max_replay, config_.max_replay);
    pnh.param("max_wait", config_.max_wait, config_.max_wait);
    pnh.param("laser_height", config_.laser_height, config_.laser_height);
    pnh.param("row_noise_adapt_time", config_.row_noise_adapt_time, config_.row_noise_adapt_time);
    pnh.param("tree_bearings", config_.tree_bearings, config_.tree_bearings);
    pnh.param("tree_position_sigma", config_.tree_position_sigma, config_.tree_position_sigma);
    pnh.param("row_noise_prior_factor", config_.row_noise_prior_factor,
              config_.row_noise_prior_factor);
    pnh.param("extrapolate_output", config_.extrapolate_output, config_.extrapolate_output);
    pnh.param("unknown_speed_sigma", config_.unknown_speed_sigma, config_.unknown_speed_sigma);
    pnh.param("unknown_turn_rate_sigma", config_.unknown_turn_rate_sigma,
              config_.unknown_turn_rate_sigma);
    pnh.param("history_interval", config_.history_interval, config_.history_interval);
    // A bag loop or simulator restart jumps back by far more than 5 s; a message that is
    // merely late (a loaded machine) is re-filtered from the history, not a reset.
    config_.time_jump_reset = 5.0;
    pnh.param("time_jump_reset", config_.time_jump_reset, config_.time_jump_reset);
    pnh.param("min_init_quality", config_.min_init_quality, config_.min_init_quality);
    double status_wait = 0.3;  // s of stamps
    pnh.param("status_wait", status_wait, status_wait);
    if (!(status_wait >= 0.0)) throw std::invalid_argument("parameter ~status_wait must be >= 0 s");
    pairing_ = FixQualityPairing<sensor_msgs::NavSatFix::ConstPtr>(status_wait);
    pnh.param("gps_bias_share", config_.gps_bias_share, config_.gps_bias_share);
    pnh.param("gps_white_adapt_fixes", config_.gps_white_adapt_fixes,
              config_.gps_white_adapt_fixes);
    pnh.param("gps_white_sigma_floor", config_.gps_white_sigma_floor,
              config_.gps_white_sigma_floor);
    pnh.param("gnss_bias_time_constant", config_.ekf.gnss_bias_time_constant,
              config_.ekf.gnss_bias_time_constant);
    pnh.param("encoder_scale_sigma", config_.ekf.encoder_scale_sigma,
              config_.ekf.encoder_scale_sigma);
    pnh.param("encoder_scale_walk", config_.ekf.encoder_scale_walk, config_.ekf.encoder_scale_walk);
    // Operator's start pose (as rviz's "2D Pose Estimate" on /initialpose): the stack then
    // needs no motion to find its heading. "x y yaw" (map frame, rad) or empty.
    std::string initial;
    pnh.param<std::string>("initial_pose", initial, "");
    if (!initial.empty()) {
      std::istringstream in(initial);
      Eigen::Vector3d p;
      if (!(in >> p.x() >> p.y() >> p.z()) || !p.allFinite())
        throw std::invalid_argument("parameter ~initial_pose = '" + initial +
                                    "' must be 'x y yaw'");
      initial_pose_ = p;
    }
    pnh.param("initial_sigma_xy", initial_sigma_xy_, 1.0);
    pnh.param("initial_sigma_yaw", initial_sigma_yaw_, 0.1);
    pnh.param("initialpose_max_speed", initialpose_max_speed_, 0.1);
    if (!(initialpose_max_speed_ >= 0.0 && initialpose_max_speed_ <= 1.0))
      throw std::invalid_argument(
          "parameter ~initialpose_max_speed = " + std::to_string(initialpose_max_speed_) +
          " m/s: must be in [0, 1] (standing still)");
    pnh.param("gate_nis", config_.gate_nis, config_.gate_nis);
    if (publish_rate_ <= 0.0 || state_rate_ <= 0.0)
      throw std::invalid_argument("parameters ~publish_rate and ~state_rate must be > 0");
    config_.validate();
  }

  bool lookupMount(const std::string& frame, tf2::Transform& out) {
    if (frame.empty()) return false;
    try {
      const auto t = tf_buffer_->lookupTransform(base_frame_, frame, ros::Time(0));
      tf2::fromMsg(t.transform, out);
      return true;
    } catch (const tf2::TransformException&) {
      return false;
    }
  }

  void tryStart(const ros::WallTimerEvent&) {
    if (localiser_) return;
    if (ros::Time::now().isZero()) {  // no /clock yet (bag not playing): the wait starts later
      started_wall_ = ros::WallTime::now();
      return;
    }
    const bool timed_out = (ros::WallTime::now() - started_wall_).toSec() > mount_timeout_;
    tf2::Transform laser, antenna;
    const bool have_laser = lookupMount(laser_frame_, laser);
    const bool have_gps = lookupMount(gps_frame_, antenna);
    if (!(have_laser && have_gps) && !timed_out) return;
    if (have_laser) {
      config_.laser_mount = {laser.getOrigin().x(), laser.getOrigin().y(),
                             tf2::getYaw(laser.getRotation())};
      // Where the scan plane cuts the canopy (base_link on the ground): the mount height.
      config_.laser_height = laser.getOrigin().z();
    }
    if (have_gps) config_.gps_lever_arm = {antenna.getOrigin().x(), antenna.getOrigin().y()};
    if (!have_laser || !have_gps)
      NODELET_WARN_STREAM("localiser: mount of " << (have_laser ? gps_frame_ : laser_frame_)
                                                 << " not on tf after " << mount_timeout_
                                                 << " s; using the parameter values");
    try {
      localiser_ = std::make_unique<Localiser>(map_, config_);
    } catch (const std::exception& e) {
      error_ = e.what();
      failed_ = true;
      NODELET_ERROR_STREAM("localiser not started: " << error_);
      mount_timer_.stop();
      return;
    }
    mount_timer_.stop();
    NODELET_INFO_STREAM("localiser started ("
                        << toString(config_.variant) << "): laser at (" << config_.laser_mount.x
                        << ", " << config_.laser_mount.y << ", " << config_.laser_height
                        << " m up), antenna at (" << config_.gps_lever_arm.x() << ", "
                        << config_.gps_lever_arm.y() << ")");
    ros::NodeHandle& nh = nh_;
    subs_.push_back(nh.subscribe("wheel/ticks", 500, &LocaliserNodelet::onTicks, this));
    subs_.push_back(nh.subscribe("steering/angle", 500, &LocaliserNodelet::onSteering, this));
    subs_.push_back(nh.subscribe("imu/data", 1000, &LocaliserNodelet::onImu, this));
    subs_.push_back(nh.subscribe("gps/fix", 100, &LocaliserNodelet::onFix, this));
    subs_.push_back(nh.subscribe("gps/status", 100, &LocaliserNodelet::onStatus, this));
    subs_.push_back(nh.subscribe("scan", 200, &LocaliserNodelet::onScan, this));
    if (use_semantic_)
      subs_.push_back(nh.subscribe("semantic/state", 20, &LocaliserNodelet::onSemantic, this));
    subs_.push_back(nh.subscribe("initialpose", 2, &LocaliserNodelet::onInitialPose, this));
    state_timer_ =
        nh.createTimer(ros::Duration(1.0 / state_rate_), &LocaliserNodelet::publishState, this);
  }

  // --- inputs ---------------------------------------------------------------------------
  // The watchdog's lifeline (localisation/heartbeat, std_msgs/Header): published from a thread
  // of its own at ~heartbeat_rate of ROS time while the processing thread turns -- it kicks a
  // wall-clock timestamp every 20 ms between its callbacks. So a killed or stopped process
  // falls silent at once, a processing thread that hangs (deadlock, endless loop) after
  // ~hang_timeout of wall time, and a long but finite processing step (a re-filtering, a
  // scan's row fit on a loaded machine) does not trip the watchdog.
  void startHeartbeat(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    double rate = 50.0;
    pnh.param("heartbeat_rate", rate, rate);
    pnh.param("hang_timeout", hang_timeout_, hang_timeout_);
    if (!(rate >= 5.0 && rate <= 1000.0) || !(hang_timeout_ > 0.05 && hang_timeout_ <= 10.0)) {
      error_ = "parameters ~heartbeat_rate = " + std::to_string(rate) + " Hz (5..1000) and " +
               "~hang_timeout = " + std::to_string(hang_timeout_) + " s (0.05..10) out of range";
      failed_ = true;
      NODELET_ERROR_STREAM("localiser: " << error_ << ": no heartbeat");
      return;
    }
    heartbeat_pub_ = nh.advertise<std_msgs::Header>("localisation/heartbeat", 10);
    last_kick_ = ros::WallTime::now().toSec();
    kick_timer_ = nh.createWallTimer(ros::WallDuration(0.02), [this](const ros::WallTimerEvent&) {
      last_kick_ = ros::WallTime::now().toSec();
    });
    ros::NodeHandle hb(nh);
    hb.setCallbackQueue(&heartbeat_queue_);
    heartbeat_timer_ = hb.createTimer(ros::Duration(1.0 / rate), [this](const ros::TimerEvent&) {
      const ros::Time now = ros::Time::now();
      if (now.isZero() || failed_) return;
      const double stalled = ros::WallTime::now().toSec() - last_kick_;
      if (stalled > hang_timeout_) {
        NODELET_ERROR_STREAM_THROTTLE(
            5.0, "localiser: processing stalled for " << stalled << " s: heartbeat withheld");
        return;
      }
      std_msgs::Header h;
      h.stamp = now;
      heartbeat_pub_.publish(h);
    });
    heartbeat_spinner_ = std::make_unique<ros::AsyncSpinner>(1, &heartbeat_queue_);
    heartbeat_spinner_->start();
  }

  void onInitialPose(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& m) {
    Eigen::Matrix3d cov;
    const int idx[3] = {0, 1, 5};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) cov(r, c) = m->pose.covariance[idx[r] * 6 + idx[c]];
    if (!(cov.diagonal().array() > 0.0).all())
      cov = Eigen::Vector3d(initial_sigma_xy_ * initial_sigma_xy_,
                            initial_sigma_xy_ * initial_sigma_xy_,
                            initial_sigma_yaw_ * initial_sigma_yaw_)
                .asDiagonal();
    const double t = m->header.stamp.isZero() ? last_input_.toSec() : m->header.stamp.toSec();
    // Guarded: only standing or lost (a pose while driving would jump the estimate under a
    // moving tractor); refused with a warning and on /diagnostics.
    if (const auto why = localiser_->initialPoseRefusal(initialpose_max_speed_)) {
      ++initialposes_refused_;
      last_refusal_ = *why;
      NODELET_WARN_STREAM("localiser: /initialpose refused: " << *why);
      return;
    }
    try {
      localiser_->initialise(
          t,
          {m->pose.pose.position.x, m->pose.pose.position.y, tf2::getYaw(m->pose.pose.orientation)},
          cov);
      ++initialposes_accepted_;
      NODELET_INFO_STREAM("localiser: initialised from /initialpose at t = " << t);
    } catch (const std::exception& e) {
      NODELET_WARN_STREAM("localiser: /initialpose refused: " << e.what());
    }
  }

  void initialiseFromParameter(const ros::Time& stamp) {
    if (!initial_pose_ || localiser_->initialised()) return;
    const Eigen::Matrix3d cov = Eigen::Vector3d(initial_sigma_xy_ * initial_sigma_xy_,
                                                initial_sigma_xy_ * initial_sigma_xy_,
                                                initial_sigma_yaw_ * initial_sigma_yaw_)
                                    .asDiagonal();
    localiser_->initialise(stamp.toSec(), *initial_pose_, cov);
    initial_pose_.reset();
    NODELET_INFO_STREAM("localiser: initialised from ~initial_pose at t = " << stamp);
  }

  void onTicks(const orchard_msgs::WheelTicks::ConstPtr& m) {
    localiser_->addEncoders(m->header.stamp.toSec(), m->left, m->right);
    afterInput(m->header.stamp);
  }
  void onSteering(const orchard_msgs::SteeringAngle::ConstPtr& m) {
    localiser_->addSteering(m->header.stamp.toSec(), m->angle);
    afterInput(m->header.stamp);
  }
  void onImu(const sensor_msgs::Imu::ConstPtr& m) {
    localiser_->addGyro(m->header.stamp.toSec(), m->angular_velocity.z);
    afterInput(m->header.stamp);
  }
  // A fix goes to the localiser with the quality of the GnssStatus of its own stamp
  // (FixQualityPairing: the two topics arrive in either order).
  void onStatus(const orchard_msgs::GnssStatus::ConstPtr& m) {
    pairing_.addStatus(m->header.stamp.toSec(), m->quality);
    releaseFixes();
  }
  void onFix(const sensor_msgs::NavSatFix::ConstPtr& m) {
    if (m->status.status < sensor_msgs::NavSatStatus::STATUS_FIX || !std::isfinite(m->latitude) ||
        !std::isfinite(m->longitude)) {
      ++fixes_without_position_;
      return;
    }
    pairing_.addFix(m->header.stamp.toSec(), m);
    releaseFixes();
  }
  void releaseFixes() {
    for (const auto& [fix, quality] : pairing_.release()) processFix(fix, quality);
  }
  void processFix(const sensor_msgs::NavSatFix::ConstPtr& m, int quality) {
    const Eigen::Vector2d xy = map_->datum().wgs84ToMap({m->latitude, m->longitude});
    Eigen::Matrix2d cov;
    // NavSatFix covariance is ENU = the map's x, y (grid and true north differ by the
    // meridian convergence, a few degrees at most: negligible for a covariance).
    cov << m->position_covariance[0], m->position_covariance[1], m->position_covariance[3],
        m->position_covariance[4];
    if (quality < 0) {  // no GnssStatus: take what NavSatStatus says
      quality = m->status.status == sensor_msgs::NavSatStatus::STATUS_GBAS_FIX   ? 4
                : m->status.status == sensor_msgs::NavSatStatus::STATUS_SBAS_FIX ? 2
                                                                                 : 1;
    }
    localiser_->addGps(m->header.stamp.toSec(), xy, cov, quality);
    afterInput(m->header.stamp);
  }
  void onScan(const sensor_msgs::LaserScan::ConstPtr& m) {
    LaserScan2D scan;
    scan.ranges.assign(m->ranges.begin(), m->ranges.end());
    scan.angle_min = m->angle_min;
    scan.angle_increment = m->angle_increment;
    scan.range_min = m->range_min;
    scan.range_max = m->range_max;
    if (!use_semantic_) {
      // No semantic observer in this launch: the map's label at the estimated pose.
      const LocaliserEstimate e = localiser_->estimate();
      if (e.valid)
        localiser_->setSemanticState(m->header.stamp.toSec(),
                                     orchard_map::labelName(map_->labelAt(e.pose.head<2>())));
    }
    localiser_->addScan(m->header.stamp.toSec(), scan);
    afterInput(m->header.stamp);
    publishRowLines(m->header.stamp);
  }
  void onSemantic(const orchard_msgs::SemanticState::ConstPtr& m) {
    const std::string name = semanticName(m->state);
    if (name.empty()) {
      ++bad_semantic_;
      return;
    }
    // The semantic supervisor decides whether row features may be fused (consistent and a row
    // state on both sides): row_features_trusted.
    localiser_->setSemanticState(m->header.stamp.toSec(), name, m->row_features_trusted);
  }

  // --- outputs --------------------------------------------------------------------------
  void afterInput(const ros::Time& stamp) {
    initialiseFromParameter(stamp);
    if (localiser_->resets() != resets_seen_) {
      resets_seen_ = localiser_->resets();
      NODELET_WARN_STREAM("localiser: time jumped back from " << last_input_ << " to " << stamp
                                                              << "; reset, resetting tf");
      tf_buffer_->clear();
      last_published_ = ros::Time();
      last_input_ = stamp;
    }
    if (stamp > last_input_) last_input_ = stamp;
    const LocaliserEstimate e = localiser_->estimate();
    if (!e.valid || e.stamp <= 0.0) return;
    const ros::Time t(e.stamp);
    if (!last_published_.isZero() && (t - last_published_).toSec() < 1.0 / publish_rate_) return;
    last_published_ = t;
    publishEstimate(e, t);
  }

  void publishEstimate(const LocaliserEstimate& e, const ros::Time& t) {
    nav_msgs::Odometry o;
    o.header.stamp = t;
    o.header.frame_id = map_frame_;
    o.child_frame_id = base_frame_;
    o.pose.pose.position.x = e.pose.x();
    o.pose.pose.position.y = e.pose.y();
    tf2::Quaternion q;
    q.setRPY(0.0, 0.0, e.pose.z());
    o.pose.pose.orientation = tf2::toMsg(q);
    // Pose covariance (x, y, z, roll, pitch, yaw): a planar filter; z, roll and pitch are
    // not estimated but fixed by construction (base_link on the ground plane), reported as
    // (1 cm)^2 and (0.01 rad)^2 -- as robot_localization's two_d_mode does -- so that
    // consumers (and rviz's ellipsoid) see a planar uncertainty, not a 1 km sphere.
    const int idx[3] = {0, 1, 5};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) o.pose.covariance[idx[r] * 6 + idx[c]] = e.covariance(r, c);
    o.pose.covariance[2 * 6 + 2] = 1e-4;
    o.pose.covariance[3 * 6 + 3] = o.pose.covariance[4 * 6 + 4] = 1e-4;
    if (e.gives != ModeGives::kPose) o.pose.covariance[5 * 6 + 5] = 1e6;  // heading not known
    o.twist.twist.linear.x = e.speed;
    o.twist.twist.angular.z = e.yaw_rate;
    o.twist.covariance[0] = e.var_speed;
    o.twist.covariance[35] = e.var_yaw_rate;
    for (int i = 1; i < 5; ++i) o.twist.covariance[i * 6 + i] = 1e-4;  // planar, as above
    odom_pub_.publish(o);
    if (!publish_tf_) return;
    // map -> odom = map_T_base * (odom_T_base)^-1 at the filter's own stamp (where odom ->
    // base_link exists), stamped ahead by the processing delay and the tolerance (as amcl).
    const ros::Time tf_time(e.filter_stamp);
    geometry_msgs::TransformStamped odom_base;
    try {
      odom_base =
          tf_buffer_->lookupTransform(odom_frame_, base_frame_, tf_time, ros::Duration(0.0));
    } catch (const tf2::TransformException& ex) {
      ++tf_misses_;
      return;
    }
    tf2::Transform map_base, odom_base_tf;
    map_base.setOrigin(tf2::Vector3(e.filter_pose.x(), e.filter_pose.y(), 0.0));
    tf2::Quaternion qf;
    qf.setRPY(0.0, 0.0, e.filter_pose.z());
    map_base.setRotation(qf);
    tf2::fromMsg(odom_base.transform, odom_base_tf);
    geometry_msgs::TransformStamped out;
    out.header.stamp = t + ros::Duration(transform_tolerance_);  // as amcl: valid a bit ahead
    out.header.frame_id = map_frame_;
    out.child_frame_id = odom_frame_;
    out.transform = tf2::toMsg(map_base * odom_base_tf.inverse());
    tf_broadcaster_->sendTransform(out);
  }

  void publishState(const ros::TimerEvent&) {
    const ros::Time now = last_input_.isZero() ? ros::Time::now() : last_input_;
    const Supervisor& s = localiser_->supervisor();
    orchard_msgs::LocalisationSupervisorState st;
    st.header.stamp = now;
    st.header.frame_id = map_frame_;
    st.sensors = s.model().sensors();
    for (bool b : s.validity()) st.valid.push_back(b);
    st.rows_fused = localiser_->rowFeaturesFused();
    st.mode = s.mode();
    if (!localiser_->initialised())
      st.mode = orchard_msgs::LocalisationSupervisorState::MODE_INITIALISING;
    st.motion_model = localiser_->estimate().motion_model;
    state_pub_.publish(st);
    orchard_msgs::Residuals r;
    r.header = st.header;
    for (const ResidualReport& rr : localiser_->residuals()) {
      if (!rr.active) continue;
      r.names.push_back(rr.name);
      r.values.push_back(rr.statistic);
      r.thresholds.push_back(rr.threshold);
      r.alarm.push_back(rr.alarm);
    }
    residual_pub_.publish(r);
  }

  void publishRowLines(const ros::Time& stamp) {
    if (rows_pub_.getNumSubscribers() == 0) return;
    const LocaliserEstimate e = localiser_->estimate();
    visualization_msgs::MarkerArray a;
    visualization_msgs::Marker m;
    m.header.stamp = stamp;
    m.header.frame_id = map_frame_;
    m.ns = "row_lines";
    m.id = 0;
    m.type = visualization_msgs::Marker::LINE_LIST;
    m.action = visualization_msgs::Marker::ADD;
    m.pose.orientation.w = 1.0;
    m.scale.x = 0.08;
    m.color.r = 1.0f;
    m.color.g = 0.5f;
    m.color.a = 1.0f;
    m.lifetime = ros::Duration(0.5);
    if (e.valid) {
      for (const RowFeature& f : localiser_->lastRowFeatures()) {
        // The fitted line seen from the estimate: direction psi - heading, base_link at the
        // signed distance lateral_offset to its left.
        const double a_line = e.pose.z() - f.heading;
        const Eigen::Vector2d d(std::cos(a_line), std::sin(a_line));
        const Eigen::Vector2d n(-d.y(), d.x());
        const Eigen::Vector2d foot = e.pose.head<2>() - n * f.lateral_offset;
        for (double s : {-4.0, 8.0}) {
          geometry_msgs::Point p;
          p.x = foot.x() + s * d.x();
          p.y = foot.y() + s * d.y();
          p.z = 0.3;
          m.points.push_back(p);
        }
      }
    }
    if (m.points.empty()) m.action = visualization_msgs::Marker::DELETE;
    a.markers.push_back(m);
    rows_pub_.publish(a);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (!error_.empty()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, error_);
      return;
    }
    if (!localiser_) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "waiting for the sensor mounts on tf");
      return;
    }
    const Supervisor& s = localiser_->supervisor();
    if (!localiser_->initialised()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   "not initialised (waiting for GPS and motion)");
    } else if (s.lost()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "lost: no position source usable");
    } else if (s.mode() != s.model().modes().front().name) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "degraded mode " + s.mode());
    } else {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "mode " + s.mode());
    }
    stat.add("variant", toString(config_.variant));
    stat.add("mode", s.mode());
    stat.add("motion model", localiser_->estimate().motion_model);
    std::string excluded;
    for (std::size_t i = 0; i < s.validity().size(); ++i)
      if (!s.validity()[i]) excluded += (excluded.empty() ? "" : ",") + s.model().sensors()[i];
    stat.add("excluded sensors", excluded.empty() ? "none" : excluded);
    stat.add("operator poses accepted", initialposes_accepted_);
    stat.add("operator poses refused", initialposes_refused_);
    if (!last_refusal_.empty()) stat.add("last operator pose refused", last_refusal_);
    stat.add("row features",
             std::string(localiser_->rowFeaturesFused() ? "fused" : "not fused") +
                 (localiser_->rowFeaturesTrusted()
                      ? ""
                      : " (the semantic supervisor distrusts them: map and sensors disagree)"));
    stat.add("ambiguous alarm", s.ambiguous());
    {
      // The residual set of the usable sensors and the semantic state, against the structure.
      const VariantIsolability v = localiser_->residualSet();
      std::string active, classes;
      for (const auto& r : v.active) active += (active.empty() ? "" : " ") + r;
      for (const auto& c : v.structural_classes) {
        std::string g;
        for (const auto& x : c) g += (g.empty() ? "" : ",") + x;
        classes += (classes.empty() ? "{" : " {") + g + "}";
      }
      stat.add("active residuals", active.empty() ? "none" : active);
      stat.add("residual set", v.complete ? "isolates what the structure allows"
                                          : "short of the structure (" + classes + ")");
    }
    const LocaliserEstimate e = localiser_->estimate();
    stat.add("position sigma (m)", std::sqrt(std::max(e.covariance(0, 0), e.covariance(1, 1))));
    stat.add("heading sigma (deg)", std::sqrt(e.covariance(2, 2)) * 180.0 / M_PI);
    stat.add("gyro bias (rad/s)", e.gyro_bias);
    stat.addf("GNSS error estimate (m)", "%.3f %.3f", e.gnss_bias.x(), e.gnss_bias.y());
    stat.addf("encoder scale error", "%.4f", e.encoder_scale);
    for (int q : {4, 5, 2, 1}) {
      const double w = localiser_->gpsWhiteSigma(q);
      if (std::isfinite(w))
        stat.addf("GNSS white sigma, quality " + std::to_string(q) + " (m)", "%.4f", w);
    }
    for (const char* input : {"encoder", "steering", "gyro", "gps", "laser"}) {
      const InputCounters c = localiser_->counters(input);
      stat.addf(std::string(input) + " received/fused/stale/nonfinite/gated/excluded",
                "%ld/%ld/%ld/%ld/%ld/%ld", c.received, c.fused, c.stale, c.non_finite, c.gated,
                c.excluded);
      stat.addf(std::string(input) + " late (re-filtered) / stale",
                "%ld / %ld (lateness max %.3f s, mean %.3f s)", c.late, c.stale, c.max_lateness,
                c.mean_lateness);
      if (c.stale > 0 && stat.level == diagnostic_msgs::DiagnosticStatus::OK)
        stat.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN,
                          std::string(input) + " inputs older than the filter history dropped");
    }
    stat.add("re-filterings from the history", localiser_->refilterings());
    stat.add("processing delay (s)", e.processing_delay);
    stat.add("fixes without position", fixes_without_position_);
    stat.add("fixes without their GnssStatus", pairing_.unpaired());
    stat.add("tf lookups missed", tf_misses_);
    stat.add("bad semantic states", bad_semantic_);
  }

  ros::NodeHandle nh_;
  std::string map_frame_, odom_frame_, base_frame_;
  std::string laser_frame_ = "laser", gps_frame_ = "gps_antenna";
  bool publish_tf_ = true, use_semantic_ = true;
  double initialpose_max_speed_ = 0.1;
  double hang_timeout_ = 0.5;
  std::atomic<double> last_kick_{0.0};
  std::atomic<bool> failed_{false};
  ros::CallbackQueue heartbeat_queue_;
  std::unique_ptr<ros::AsyncSpinner> heartbeat_spinner_;
  ros::Publisher heartbeat_pub_;
  ros::Timer heartbeat_timer_;
  ros::WallTimer kick_timer_;
  long initialposes_accepted_ = 0, initialposes_refused_ = 0;
  std::string last_refusal_;
  double publish_rate_ = 50.0, state_rate_ = 10.0, transform_tolerance_ = 0.1, mount_timeout_ = 3.0;
  std::shared_ptr<const orchard_map::OrchardMap> map_;
  LocaliserConfig config_;
  std::unique_ptr<Localiser> localiser_;
  std::string error_;
  FixQualityPairing<sensor_msgs::NavSatFix::ConstPtr> pairing_;  // ~status_wait
  std::optional<Eigen::Vector3d> initial_pose_;
  double initial_sigma_xy_ = 1.0, initial_sigma_yaw_ = 0.1;
  long fixes_without_position_ = 0, tf_misses_ = 0, bad_semantic_ = 0;
  ros::Time last_input_, last_published_;
  long resets_seen_ = 0;
  ros::WallTime started_wall_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_broadcaster_;
  ros::Publisher odom_pub_, state_pub_, residual_pub_, rows_pub_;
  std::vector<ros::Subscriber> subs_;
  ros::Timer state_timer_;
  ros::WallTimer diag_timer_, mount_timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
};

}  // namespace orchard_localisation

PLUGINLIB_EXPORT_CLASS(orchard_localisation::LocaliserNodelet, nodelet::Nodelet)
