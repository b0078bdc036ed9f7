// Thin nodelet of the OctoMap obstacle grid (obstacle_grid.hpp): laser scans and stereo
// clouds moved into the map frame with tf (map -> odom -> base_link -> sensor at the
// message stamp) and inserted from the sensor origin; the ground plane for the ground
// removal is fitted on the stereo cloud (indicators.hpp fitGroundPlane, base_link) and moved
// to the map frame; a rolling window around the tractor bounds the memory.
//
// Subscribes: scan, stereo/points. Publishes: obstacle_grid/occupied (PointCloud2 of the
// occupied cell centres, map frame; the mission planner's obstacle input),
// obstacle_grid/markers (CUBE_LIST for rviz), /diagnostics.
// Parameters: see the README table "orchard_semantic/ObstacleGrid".
#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/Marker.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <pluginlib/class_list_macros.hpp>

#include "orchard_semantic/indicators.hpp"
#include "orchard_semantic/obstacle_grid.hpp"

namespace orchard_semantic {

class ObstacleGridNodelet : public nodelet::Nodelet {
 public:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("map_frame", map_frame_, "map");
    pnh.param<std::string>("base_frame", base_frame_, "base_link");
    pnh.param("publish_rate", publish_rate_, 4.0);
    pnh.param("resolution", gp_.resolution, gp_.resolution);
    gp_.max_range = 8.0;  // the LMS-200's range in its 8 m mode; farther stereo points only carve
    pnh.param("max_range", gp_.max_range, gp_.max_range);
    pnh.param("window_radius", gp_.window_radius, gp_.window_radius);
    pnh.param("ground_band", gp_.ground_band, gp_.ground_band);
    gp_.hit_ttl = 3.0;  // people walk away: a cell not seen again for 3 s is free
    pnh.param("hit_ttl", gp_.hit_ttl, gp_.hit_ttl);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("orchard_semantic");
    updater_->add("obstacle grid", this, &ObstacleGridNodelet::diagnose);
    diag_timer_ = nh.createWallTimer(
        ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
    try {
      gp_.validate();
      ip_.validate();
      if (!(publish_rate_ > 0.0))
        throw std::invalid_argument("parameter ~publish_rate must be > 0");
      grid_ = std::make_unique<ObstacleGrid>(gp_);
    } catch (const std::exception& e) {
      error_ = e.what();
      NODELET_ERROR_STREAM("obstacle grid not started: " << error_);
      return;
    }
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>(ros::Duration(10.0));
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("obstacle_grid/occupied", 2);
    marker_pub_ = nh.advertise<visualization_msgs::Marker>("obstacle_grid/markers", 2);
    scan_sub_ = nh.subscribe("scan", 20, &ObstacleGridNodelet::onScan, this);
    cloud_sub_ = nh.subscribe("stereo/points", 2, &ObstacleGridNodelet::onCloud, this);
    timer_ =
        nh.createTimer(ros::Duration(1.0 / publish_rate_), &ObstacleGridNodelet::publish, this);
  }

 private:
  bool lookup(const std::string& target, const std::string& source, const ros::Time& stamp,
              Eigen::Isometry3d& out) {
    try {
      out = tf2::transformToEigen(
          tf_buffer_->lookupTransform(target, source, stamp, ros::Duration(0.05)));
      return true;
    } catch (const tf2::TransformException&) {
      ++tf_misses_;
      return false;
    }
  }

  Eigen::Vector4d groundInMap(const Eigen::Isometry3d& map_base) const {
    // Plane n . p + d = 0 in base_link -> map: n' = R n, d' = d - n' . t.
    const Eigen::Vector3d n = map_base.linear() * ground_.normal.cast<double>();
    const double d = static_cast<double>(ground_.offset) - n.dot(map_base.translation());
    return Eigen::Vector4d(n.x(), n.y(), n.z(), d);
  }

  void onScan(const sensor_msgs::LaserScan::ConstPtr& m) {
    Eigen::Isometry3d map_sensor, map_base;
    if (!lookup(map_frame_, m->header.frame_id, m->header.stamp, map_sensor) ||
        !lookup(map_frame_, base_frame_, m->header.stamp, map_base))
      return;
    std::vector<Eigen::Vector3d> pts;
    pts.reserve(m->ranges.size());
    for (std::size_t i = 0; i < m->ranges.size(); ++i) {
      float r = m->ranges[i];
      if (std::isnan(r) || r < m->range_min) continue;
      // No return: a point beyond the grid's max_range carves free space up to max_range
      // only (the grid's range is the laser's, 8 m, by default) and marks nothing.
      if (!std::isfinite(r) || r >= m->range_max)
        r = static_cast<float>(std::max<double>(m->range_max, gp_.max_range) + 1.0);
      const double a = m->angle_min + static_cast<double>(i) * m->angle_increment;
      pts.push_back(map_sensor * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.0));
    }
    insert(pts, map_sensor.translation(), map_base, m->header.stamp.toSec());
  }

  void onCloud(const sensor_msgs::PointCloud2::ConstPtr& m) {
    Eigen::Isometry3d map_sensor, map_base, base_sensor;
    if (!lookup(map_frame_, m->header.frame_id, m->header.stamp, map_sensor) ||
        !lookup(map_frame_, base_frame_, m->header.stamp, map_base))
      return;
    base_sensor = map_base.inverse() * map_sensor;
    std::vector<Eigen::Vector3f> in_base;
    std::vector<Eigen::Vector3d> in_map;
    in_base.reserve(m->width * m->height);
    in_map.reserve(m->width * m->height);
    for (sensor_msgs::PointCloud2ConstIterator<float> x(*m, "x"), y(*m, "y"), z(*m, "z");
         x != x.end(); ++x, ++y, ++z) {
      const Eigen::Vector3d p(*x, *y, *z);
      if (!p.allFinite()) continue;
      in_base.push_back((base_sensor * p).cast<float>());
      in_map.push_back(map_sensor * p);
    }
    ground_ = fitGroundPlane(in_base, ip_);
    insert(in_map, map_sensor.translation(), map_base, m->header.stamp.toSec());
  }

  void insert(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& origin,
              const Eigen::Isometry3d& map_base, double stamp) {
    const auto t0 = std::chrono::steady_clock::now();
    grid_->insert(pts, origin, groundInMap(map_base), stamp);
    expired_ += grid_->expire(stamp);
    deleted_ += grid_->setTractorPosition(map_base.translation().head<2>());
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++frames_;
    time_sum_ += dt;
    time_max_ = std::max(time_max_, dt);
    last_stamp_ = ros::Time::now();
  }

  void publish(const ros::TimerEvent&) {
    if (frames_ == 0) return;
    const std::vector<Eigen::Vector3d> cells = grid_->occupiedCentres();
    occupied_ = cells.size();
    sensor_msgs::PointCloud2 c;
    c.header.stamp = last_stamp_;
    c.header.frame_id = map_frame_;
    sensor_msgs::PointCloud2Modifier mod(c);
    mod.setPointCloud2FieldsByString(1, "xyz");
    mod.resize(cells.size());
    sensor_msgs::PointCloud2Iterator<float> x(c, "x"), y(c, "y"), z(c, "z");
    for (const auto& p : cells) {
      *x = static_cast<float>(p.x());
      *y = static_cast<float>(p.y());
      *z = static_cast<float>(p.z());
      ++x, ++y, ++z;
    }
    cloud_pub_.publish(c);
    if (marker_pub_.getNumSubscribers() == 0) return;
    visualization_msgs::Marker mk;
    mk.header = c.header;
    mk.ns = "obstacle_grid";
    mk.type = visualization_msgs::Marker::CUBE_LIST;
    mk.pose.orientation.w = 1.0;
    mk.scale.x = mk.scale.y = mk.scale.z = gp_.resolution;
    mk.color.r = 0.9f;
    mk.color.g = 0.2f;
    mk.color.b = 0.9f;
    mk.color.a = 0.6f;
    for (const auto& p : cells) {
      geometry_msgs::Point q;
      q.x = p.x();
      q.y = p.y();
      q.z = p.z();
      mk.points.push_back(q);
    }
    marker_pub_.publish(mk);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (!error_.empty()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, error_);
      return;
    }
    if (frames_ == 0)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   "no frame inserted yet (needs tf map -> sensors)");
    else
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "mapping");
    stat.add("frames inserted", frames_);
    stat.add("mean insert time (ms)",
             frames_ ? 1e3 * time_sum_ / static_cast<double>(frames_) : 0.0);
    stat.add("max insert time (ms)", 1e3 * time_max_);
    stat.add("occupied cells", occupied_);
    stat.add("leaves deleted by the rolling window", deleted_);
    stat.add("ground plane fitted", ground_.fitted);
    stat.add("cells expired (ttl)", expired_);
    stat.add("tf misses", tf_misses_);
  }

  std::string map_frame_, base_frame_, error_;
  double publish_rate_ = 4.0;
  ObstacleGridParams gp_;
  IndicatorParams ip_;
  std::unique_ptr<ObstacleGrid> grid_;
  Plane ground_;
  long frames_ = 0, tf_misses_ = 0;
  std::size_t deleted_ = 0, occupied_ = 0, expired_ = 0;
  double time_sum_ = 0.0, time_max_ = 0.0;
  ros::Time last_stamp_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Publisher cloud_pub_, marker_pub_;
  ros::Subscriber scan_sub_, cloud_sub_;
  ros::Timer timer_;
  ros::WallTimer diag_timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
};

}  // namespace orchard_semantic

PLUGINLIB_EXPORT_CLASS(orchard_semantic::ObstacleGridNodelet, nodelet::Nodelet)
