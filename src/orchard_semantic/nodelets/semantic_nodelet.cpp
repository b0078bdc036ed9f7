// Thin nodelet of the semantic level: per laser scan, the perception indicators
// (indicators.hpp) from the scan and the latest stereo cloud, quantised by the trained model
// and fed to the stochastic automaton's observer (automaton.hpp) with the motion input; the
// semantic supervisor (semantic_supervisor.hpp) compares the estimate with the map at the
// estimated pose. Messages in and out; the decisions are the cores'.
//
// Subscribes: scan, stereo/points, localisation/odometry (pose, speed, yaw rate), odom (the
// wheel odometry: before the localiser has a pose -- self-start -- the observer runs on it,
// without the map check: map_state 0, consistent and row_features_trusted false).
// Publishes: semantic/state (orchard_msgs/SemanticState, every field of INTERFACES.md plus
// the extensions), semantic/indicators, /diagnostics.
// Parameters: see the README table "orchard_semantic/Semantic".
#include <diagnostic_updater/diagnostic_updater.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <orchard_msgs/SemanticIndicators.h>
#include <orchard_msgs/SemanticState.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2/utils.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/Marker.h>

#include <chrono>
#include <memory>
#include <pluginlib/class_list_macros.hpp>
#include <sstream>

#include "orchard_map/orchard_map.hpp"
#include "orchard_semantic/automaton.hpp"
#include "orchard_semantic/indicators.hpp"
#include "orchard_semantic/semantic_supervisor.hpp"

namespace orchard_semantic {

class SemanticNodelet : public nodelet::Nodelet {
 public:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("base_frame", base_frame_, "base_link");
    pnh.param("cloud_max_age", cloud_max_age_, 0.3);
    pnh.param("pose_max_age", pose_max_age_, 0.5);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("orchard_semantic");
    updater_->add("semantic", this, &SemanticNodelet::diagnose);
    diag_timer_ = nh.createWallTimer(
        ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
    try {
      configure(pnh);
    } catch (const std::exception& e) {
      error_ = e.what();
      NODELET_ERROR_STREAM("semantic observer not started: " << error_);
      return;
    }
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>(ros::Duration(10.0));
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);
    state_pub_ = nh.advertise<orchard_msgs::SemanticState>("semantic/state", 20);
    ind_pub_ = nh.advertise<orchard_msgs::SemanticIndicators>("semantic/indicators", 20);
    marker_pub_ = nh.advertise<visualization_msgs::Marker>("semantic/marker", 5);
    scan_sub_ = nh.subscribe("scan", 20, &SemanticNodelet::onScan, this);
    cloud_sub_ = nh.subscribe("stereo/points", 2, &SemanticNodelet::onCloud, this);
    pose_sub_ = nh.subscribe("localisation/odometry", 20, &SemanticNodelet::onPose, this);
    odom_sub_ = nh.subscribe("odom", 20, &SemanticNodelet::onOdom, this);
  }

 private:
  void configure(ros::NodeHandle& pnh) {
    std::string map_file, model_file, supervisor_file;
    if (!pnh.getParam("map_file", map_file) || map_file.empty())
      throw std::invalid_argument("parameter ~map_file is not set (path to a map YAML file)");
    map_ = std::make_shared<const orchard_map::OrchardMap>(
        orchard_map::OrchardMap::loadFile(map_file));
    const std::string config = ros::package::getPath("orchard_semantic") + "/config/";
    pnh.param<std::string>("model_file", model_file, config + "semantic_model.yaml");
    pnh.param<std::string>("supervisor_file", supervisor_file, config + "semantic_supervisor.yaml");
    model_ = std::make_unique<SemanticModel>(SemanticModel::loadFile(model_file));
    indices_ = model_->featureIndices(IndicatorFrame::names());
    ObserverOptions oo;
    pnh.param("observer_floor", oo.floor, 1e-6);
    pnh.param("possible_threshold", oo.possible_threshold, 1e-3);
    observer_ = std::make_unique<Observer>(model_->automaton(), oo);
    supervisor_ = std::make_unique<SemanticSupervisor>(
        SemanticSupervisorConfig::loadFile(supervisor_file), map_.get());
    std::vector<double> mount;
    if (pnh.getParam("laser_mount", mount)) {
      if (mount.size() != 4)
        throw std::invalid_argument("parameter ~laser_mount must be [x, y, z, yaw]");
      params_.laser_mount = {mount[0], mount[1], mount[2], mount[3]};
    }
    params_.validate();
    memory_ = std::make_unique<WallMemory>(params_);
    NODELET_INFO_STREAM("semantic observer: model "
                        << model_file << " (" << model_->features().size() << " features, "
                        << model_->alphabet().size() << " output symbols, "
                        << model_->motion().inputs() << " inputs)");
  }

  void onPose(const nav_msgs::Odometry::ConstPtr& m) {
    pose_ = {m->pose.pose.position.x, m->pose.pose.position.y,
             tf2::getYaw(m->pose.pose.orientation)};
    speed_ = m->twist.twist.linear.x;
    yaw_rate_ = m->twist.twist.angular.z;
    pose_stamp_ = m->header.stamp;
  }

  // Wheel odometry (odom frame): the observer's motion and wall memory before the first pose.
  void onOdom(const nav_msgs::Odometry::ConstPtr& m) {
    odom_pose_ = {m->pose.pose.position.x, m->pose.pose.position.y,
                  tf2::getYaw(m->pose.pose.orientation)};
    odom_speed_ = m->twist.twist.linear.x;
    odom_yaw_rate_ = m->twist.twist.angular.z;
    odom_stamp_ = m->header.stamp;
  }

  void onCloud(const sensor_msgs::PointCloud2::ConstPtr& m) {
    Eigen::Isometry3d T;
    try {
      T = tf2::transformToEigen(
          tf_buffer_->lookupTransform(base_frame_, m->header.frame_id, ros::Time(0)));
    } catch (const tf2::TransformException& e) {
      ++tf_misses_;
      return;
    }
    const Eigen::Isometry3f Tf = T.cast<float>();
    cloud_.clear();
    cloud_.reserve(m->width * m->height);
    for (sensor_msgs::PointCloud2ConstIterator<float> x(*m, "x"), y(*m, "y"), z(*m, "z");
         x != x.end(); ++x, ++y, ++z) {
      const Eigen::Vector3f p(*x, *y, *z);
      if (p.allFinite()) cloud_.push_back(Tf * p);
    }
    cloud_stamp_ = m->header.stamp;
  }

  void onScan(const sensor_msgs::LaserScan::ConstPtr& m) {
    if (!mount_known_) lookupLaserMount(m->header.frame_id);
    if (!pose_stamp_.isZero() && (m->header.stamp - pose_stamp_).toSec() > pose_max_age_) {
      ++stale_pose_frames_;
      return;  // no pose: no map state, no row end; wait for the localisation
    }
    // No localisation pose yet (self-start): the wheel odometry, the map unchecked.
    const bool unlocalised = pose_stamp_.isZero();
    if (unlocalised &&
        (odom_stamp_.isZero() || std::abs((m->header.stamp - odom_stamp_).toSec()) > pose_max_age_))
      return;
    if (unlocalised != was_unlocalised_) memory_->reset();  // odom and map frames differ
    was_unlocalised_ = unlocalised;
    const Pose2& pose = unlocalised ? odom_pose_ : pose_;
    const double speed = unlocalised ? odom_speed_ : speed_;
    const double yaw_rate = unlocalised ? odom_yaw_rate_ : yaw_rate_;
    PlanarScan scan;
    scan.ranges = m->ranges;
    scan.angle_min = m->angle_min;
    scan.angle_increment = m->angle_increment;
    scan.range_min = m->range_min;
    scan.range_max = m->range_max;
    static const std::vector<Eigen::Vector3f> kNoCloud;
    const bool cloud_fresh = !cloud_stamp_.isZero() &&
                             std::abs((m->header.stamp - cloud_stamp_).toSec()) <= cloud_max_age_;
    if (!cloud_fresh) ++frames_without_cloud_;
    const auto t0 = std::chrono::steady_clock::now();
    const IndicatorFrame f = computeIndicators(scan, cloud_fresh ? cloud_ : kNoCloud, pose, params_,
                                               memory_.get(), m->header.stamp.toSec());
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::vector<double> all = f.values();
    std::vector<double> frame;
    frame.reserve(indices_.size());
    for (std::size_t i : indices_) frame.push_back(all[i]);
    const int w = model_->outputSymbol(frame);
    const int v = model_->inputSymbol(speed, yaw_rate);
    const StepStatus status = observer_->step(v, w);
    if (status == StepStatus::kInconsistent) ++inconsistent_;
    const int z = observer_->mostProbableFiltered();
    SemanticSupervisorOutput unchecked;  // no pose: the map is not consulted, nothing trusted
    unchecked.state = static_cast<orchard_map::Label>(z);
    unchecked.consistent = unchecked.compatible = false;
    const SemanticSupervisorOutput& sup =
        unlocalised
            ? unchecked
            : supervisor_->update(m->header.stamp.toSec(), static_cast<orchard_map::Label>(z),
                                  orchard_map::Point2(pose_.x, pose_.y));
    orchard_msgs::SemanticState s;
    s.header.stamp = m->header.stamp;
    s.header.frame_id = "map";
    s.state = static_cast<std::uint8_t>(z);
    for (double p : observer_->filtered()) s.probabilities.push_back(static_cast<float>(p));
    for (int q = 1; q <= kNumStates; ++q)
      if (observer_->filtered()[static_cast<std::size_t>(q - 1)] > 1e-3)
        s.possible_states.push_back(static_cast<std::uint8_t>(q));
    s.map_state = unlocalised ? 0 : static_cast<std::uint8_t>(sup.map_state);
    s.consistent = sup.consistent;
    s.input_consistent = status != StepStatus::kInconsistent;
    s.row_features_trusted = sup.row_localiser_allowed;
    state_pub_.publish(s);
    orchard_msgs::SemanticIndicators ind;
    ind.header = s.header;
    ind.names = IndicatorFrame::names();
    ind.values = all;
    for (int l : model_->levels(frame))
      ind.levels.push_back(static_cast<std::uint8_t>(std::max(0, l)));
    ind.symbol = static_cast<std::uint32_t>(std::max(0, w));
    ind.motion = static_cast<std::uint8_t>(v);
    ind.compute_time = static_cast<float>(dt);
    ind_pub_.publish(ind);
    if (marker_pub_.getNumSubscribers() > 0) publishMarker(s, sup.map_state);
    ++frames_;
    time_sum_ += dt;
    time_max_ = std::max(time_max_, dt);
    last_state_ = z;
    last_consistent_ = sup.consistent;
  }

  // The state as text above the tractor for rviz: estimate, map, probability; orange when
  // the semantic supervisor declares an inconsistency.
  void publishMarker(const orchard_msgs::SemanticState& s, orchard_map::Label map_state) {
    visualization_msgs::Marker m;
    m.header.stamp = s.header.stamp;
    m.header.frame_id = base_frame_;
    m.ns = "semantic_state";
    m.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    m.pose.position.x = 1.0;
    m.pose.position.z = 3.5;
    m.pose.orientation.w = 1.0;
    m.scale.z = 0.8;
    m.color.a = 1.0f;
    m.color.r = 1.0f;
    m.color.g = s.consistent ? 1.0f : 0.5f;
    m.color.b = s.consistent ? 1.0f : 0.0f;
    m.lifetime = ros::Duration(1.0);
    std::ostringstream text;
    text << orchard_map::labelName(static_cast<orchard_map::Label>(s.state)) << " "
         << static_cast<int>(100.0f * s.probabilities[s.state - 1] + 0.5f) << "%"
         << (s.map_state == 0 ? " (no pose: map unchecked)"
             : s.consistent   ? ""
                              : " (map: " + std::string(orchard_map::labelName(map_state)) + ")");
    m.text = text.str();
    marker_pub_.publish(m);
  }

  void lookupLaserMount(const std::string& frame) {
    try {
      const auto t = tf_buffer_->lookupTransform(base_frame_, frame, ros::Time(0));
      params_.laser_mount = {t.transform.translation.x, t.transform.translation.y,
                             t.transform.translation.z, tf2::getYaw(t.transform.rotation)};
      mount_known_ = true;
    } catch (const tf2::TransformException&) {
      // keep the parameter's mount until tf has it
    }
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (!error_.empty()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, error_);
      return;
    }
    const char* names[] = {"?",           "open_field",   "headland",
                           "dense_trees", "sparse_trees", "end_of_row"};
    if (frames_ == 0) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   "no frame yet (needs /scan and a pose or wheel odometry)");
    } else if (was_unlocalised_) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   std::string("no localisation pose: observing on the wheel odometry, the map "
                               "unchecked: sensors say ") +
                       names[last_state_]);
    } else if (!last_consistent_) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   std::string("inconsistent with the map: sensors say ") + names[last_state_]);
    } else {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, names[last_state_]);
    }
    stat.add("frames", frames_);
    stat.add("mean time per frame (ms)",
             frames_ ? 1e3 * time_sum_ / static_cast<double>(frames_) : 0.0);
    stat.add("max time per frame (ms)", 1e3 * time_max_);
    stat.add("inconsistent inputs (observer restarted)", inconsistent_);
    stat.add("frames without a fresh cloud", frames_without_cloud_);
    stat.add("frames skipped: stale pose", stale_pose_frames_);
    stat.add("tf misses", tf_misses_);
  }

  std::string base_frame_, error_;
  double cloud_max_age_ = 0.3, pose_max_age_ = 0.5;
  std::shared_ptr<const orchard_map::OrchardMap> map_;
  std::unique_ptr<SemanticModel> model_;
  std::vector<std::size_t> indices_;
  std::unique_ptr<Observer> observer_;
  std::unique_ptr<SemanticSupervisor> supervisor_;
  IndicatorParams params_;
  std::unique_ptr<WallMemory> memory_;  ///< the wall indicators' memory (resets on time jumps)
  bool mount_known_ = false;
  Pose2 pose_, odom_pose_;
  double speed_ = 0.0, yaw_rate_ = 0.0, odom_speed_ = 0.0, odom_yaw_rate_ = 0.0;
  ros::Time pose_stamp_, cloud_stamp_, odom_stamp_;
  bool was_unlocalised_ = false;
  std::vector<Eigen::Vector3f> cloud_;
  long frames_ = 0, inconsistent_ = 0, frames_without_cloud_ = 0, stale_pose_frames_ = 0,
       tf_misses_ = 0;
  double time_sum_ = 0.0, time_max_ = 0.0;
  int last_state_ = 0;
  bool last_consistent_ = true;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Publisher state_pub_, ind_pub_, marker_pub_;
  ros::Subscriber scan_sub_, cloud_sub_, pose_sub_, odom_sub_;
  ros::WallTimer diag_timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
};

}  // namespace orchard_semantic

PLUGINLIB_EXPORT_CLASS(orchard_semantic::SemanticNodelet, nodelet::Nodelet)
