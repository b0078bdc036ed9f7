// Odometry nodelet: /wheel/ticks, /steering/angle, /imu/data -> /odom (nav_msgs/Odometry,
// frame odom, child base_link, with covariance) at the encoder rate, and odom -> base_link
// on /tf (~publish_tf, default true). Thin: the model is orchard_drivers::OdometryModel.
//
// Parameters: ~calibration_file (a parameter YAML, e.g. config/odometry.yaml or what
// scripts/calibrate_odometry wrote; empty: built-in defaults), then any of the individual
// fields of that file as private parameters override it (~wheel_radius, ~encoder_scale,
// ~gyro_bias, ~heading_source, ...); ~odom_frame (odom), ~base_frame (base_link).
// The gyro is the IMU's angular_velocity.z: the IMU is mounted level (imu_link z = base_link
// z), so its yaw rate is the body's. Planar odometry: z, roll and pitch are held at 0 and get
// a small variance (1e-6) in the covariances.
// /diagnostics: message rates, rejected / duplicate / time-reset encoder messages, steps
// with a stale gyro or steering (fallback), the heading source in use.
#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <orchard_msgs/SteeringAngle.h>
#include <orchard_msgs/WheelTicks.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <tf2_ros/transform_broadcaster.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <pluginlib/class_list_macros.hpp>
#include <string>

#include "orchard_common/data_file.hpp"
#include "orchard_drivers/odometry_model.hpp"

namespace orchard_drivers {

class OdometryNodelet : public nodelet::Nodelet {
 public:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    OdometryParameters p;
    std::string file;
    pnh.param<std::string>("calibration_file", file, "");
    try {
      if (!file.empty()) p = loadOdometryParameters(file);
      readOverrides(pnh, p);
      model_ = std::make_unique<OdometryModel>(p);
    } catch (const std::exception& e) {
      NODELET_FATAL("odometry: %s", e.what());
      throw;
    }
    pnh.param<bool>("publish_tf", publish_tf_, true);
    pnh.param<std::string>("odom_frame", odom_frame_, "odom");
    pnh.param<std::string>("base_frame", base_frame_, "base_link");
    NODELET_INFO(
        "odometry: %s; wheel radius %.4f m, track %.3f m, wheelbase %.3f m, %d counts/rev, "
        "encoder scale %.5f, steering offset %.5f rad, gyro bias %.5f rad/s, heading %s",
        file.empty() ? "built-in parameters" : file.c_str(), p.wheel_radius, p.track_width,
        p.wheelbase, p.counts_per_rev, p.encoder_scale, p.steering_offset, p.gyro_bias,
        toString(p.heading_source).c_str());

    odom_pub_ = nh.advertise<nav_msgs::Odometry>("odom", 50);
    if (publish_tf_) tf_ = std::make_unique<tf2_ros::TransformBroadcaster>();
    ticks_sub_ = nh.subscribe("wheel/ticks", 100, &OdometryNodelet::onTicks, this);
    steer_sub_ = nh.subscribe("steering/angle", 100, &OdometryNodelet::onSteering, this);
    imu_sub_ = nh.subscribe("imu/data", 200, &OdometryNodelet::onImu, this);

    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("wheel encoders, steering transducer, gyro");
    updater_->add("odometry", this, &OdometryNodelet::diagnose);
    diag_timer_ =
        nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) { updater_->update(); });
  }

 private:
  static void readOverrides(ros::NodeHandle& pnh, OdometryParameters& p) {
    auto d = [&](const char* name, double& v) { pnh.getParam(name, v); };
    d("wheel_radius", p.wheel_radius);
    d("track_width", p.track_width);
    d("wheelbase", p.wheelbase);
    pnh.getParam("counts_per_rev", p.counts_per_rev);
    d("encoder_scale", p.encoder_scale);
    d("steering_offset", p.steering_offset);
    d("gyro_bias", p.gyro_bias);
    d("gyro_timeout", p.gyro_timeout);
    d("steering_timeout", p.steering_timeout);
    d("max_wheel_speed", p.max_wheel_speed);
    pnh.getParam("max_consecutive_rejects", p.max_consecutive_rejects);
    d("sigma_distance", p.sigma_distance);
    d("sigma_gyro_rate", p.sigma_gyro_rate);
    d("sigma_gyro_bias", p.sigma_gyro_bias);
    d("sigma_steering", p.sigma_steering);
    d("sigma_heading_per_m", p.sigma_heading_per_m);
    std::string hs;
    if (pnh.getParam("heading_source", hs) && !hs.empty()) {  // empty: as in the file
      const auto s = headingSourceFromString(hs);
      if (!s) {
        throw std::invalid_argument("parameter ~heading_source = " + hs +
                                    ": expected gyro, steering or encoders-differential");
      }
      p.heading_source = *s;
    }
    p.validate();
  }

  void onTicks(const orchard_msgs::WheelTicks::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++n_ticks_;
    const auto r = model_->addEncoders(m->header.stamp.toSec(), m->left, m->right);
    using R = OdometryModel::EncoderResult;
    if (r == R::Rejected || r == R::Duplicate) return;
    publish(m->header.stamp);
  }

  void onSteering(const orchard_msgs::SteeringAngle::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++n_steering_;
    model_->addSteering(m->header.stamp.toSec(), m->angle);
  }

  void onImu(const sensor_msgs::Imu::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++n_imu_;
    model_->addGyro(m->header.stamp.toSec(), m->angular_velocity.z);
  }

  void publish(const ros::Time& stamp) {
    const OdometryState& s = model_->state();
    nav_msgs::Odometry o;
    o.header.stamp = stamp;
    o.header.frame_id = odom_frame_;
    o.child_frame_id = base_frame_;
    o.pose.pose.position.x = s.x;
    o.pose.pose.position.y = s.y;
    o.pose.pose.orientation.z = std::sin(0.5 * s.yaw);
    o.pose.pose.orientation.w = std::cos(0.5 * s.yaw);
    const int idx[3] = {0, 1, 5};  // x, y, yaw in the 6x6 (x y z roll pitch yaw)
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) o.pose.covariance[idx[i] * 6 + idx[j]] = s.covariance(i, j);
    }
    o.pose.covariance[2 * 6 + 2] = o.pose.covariance[3 * 6 + 3] = o.pose.covariance[4 * 6 + 4] =
        1e-6;
    o.twist.twist.linear.x = s.v;
    o.twist.twist.angular.z = s.yaw_rate;
    o.twist.covariance[0] = s.var_v;
    o.twist.covariance[35] = s.var_yaw_rate;
    for (int i = 1; i < 5; ++i) o.twist.covariance[i * 6 + i] = 1e-6;
    odom_pub_.publish(o);
    if (tf_) {
      geometry_msgs::TransformStamped t;
      t.header = o.header;
      t.child_frame_id = base_frame_;
      t.transform.translation.x = s.x;
      t.transform.translation.y = s.y;
      t.transform.rotation = o.pose.pose.orientation;
      tf_->sendTransform(t);
    }
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    std::lock_guard<std::mutex> lock(mutex_);
    const ros::Time now = ros::Time::now();
    const double span = last_diag_.isZero() ? 0.0 : (now - last_diag_).toSec();
    auto rate = [&](long n, long& last) {
      const double r = span > 0.0 ? static_cast<double>(n - last) / span : 0.0;
      last = n;
      return r;
    };
    const double r_ticks = rate(n_ticks_, last_ticks_);
    const double r_steer = rate(n_steering_, last_steering_);
    const double r_imu = rate(n_imu_, last_imu_);
    last_diag_ = now;
    const OdometryStats& st = model_->stats();
    stat.add("encoder rate (Hz)", r_ticks);
    stat.add("steering rate (Hz)", r_steer);
    stat.add("gyro rate (Hz)", r_imu);
    stat.add("encoder messages", st.encoder_messages);
    stat.add("rejected count jumps", st.rejected_jumps);
    stat.add("counter resets", st.count_resets);
    stat.add("duplicate stamps", st.duplicates);
    stat.add("time jumps backwards", st.time_resets);
    stat.add("steps with stale gyro", st.gyro_stale_steps);
    stat.add("steps with stale steering", st.steering_stale_steps);
    stat.add("heading source configured", toString(model_->params().heading_source));
    stat.add("heading source used", toString(model_->state().heading_used));
    stat.add("distance travelled (m)", model_->state().distance);
    const long new_rejects = st.rejected_jumps - last_rejects_;
    const long new_stale = st.gyro_stale_steps - last_stale_;
    last_rejects_ = st.rejected_jumps;
    last_stale_ = st.gyro_stale_steps;
    if (span > 0.0 && r_ticks == 0.0) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "no wheel encoder messages");
    } else if (new_rejects > 0) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "implausible encoder count jumps");
    } else if (new_stale > 0 && model_->params().heading_source == HeadingSource::Gyro) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   "gyro stale: heading from " + toString(model_->state().heading_used));
    } else {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "ok");
    }
  }

  std::mutex mutex_;
  std::unique_ptr<OdometryModel> model_;
  bool publish_tf_ = true;
  std::string odom_frame_, base_frame_;
  ros::Publisher odom_pub_;
  ros::Subscriber ticks_sub_, steer_sub_, imu_sub_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::Timer diag_timer_;
  ros::Time last_diag_;
  long n_ticks_ = 0, n_steering_ = 0, n_imu_ = 0;
  long last_ticks_ = 0, last_steering_ = 0, last_imu_ = 0;
  long last_rejects_ = 0, last_stale_ = 0;
};

}  // namespace orchard_drivers

PLUGINLIB_EXPORT_CLASS(orchard_drivers::OdometryNodelet, nodelet::Nodelet)
