// Thin nodelet: GNSS fixes (WGS84) into the map frame through the map's datum, for rviz and
// for legacy consumers that want a pose: /gps/fix -> /gps/fix_map (PoseWithCovarianceStamped
// of the antenna in `map`) and /gps/trail (a marker with the last fixes, coloured by status).
#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/NavSatFix.h>
#include <visualization_msgs/Marker.h>

#include <cmath>
#include <deque>
#include <memory>
#include <optional>
#include <pluginlib/class_list_macros.hpp>

#include "orchard_common/data_file.hpp"
#include "orchard_map/orchard_map.hpp"

namespace orchard_map {

class FixToMapNodelet : public nodelet::Nodelet {
 public:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("frame_id", frame_id_, "map");
    pnh.param("trail_length", trail_length_, 600);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("orchard_map");
    updater_->add("fix_to_map", this, &FixToMapNodelet::diagnose);
    std::string file;
    if (trail_length_ < 1) {
      error_ = "parameter ~trail_length = " + std::to_string(trail_length_) + " must be >= 1";
    } else if (!pnh.getParam("map_file", file) || file.empty()) {
      error_ = "parameter ~map_file is not set (path to a map YAML file)";
    } else {
      try {
        datum_ = OrchardMap::loadFile(file).datum();
      } catch (const orchard_common::DataFileError& e) {
        error_ = e.what();
      }
    }
    if (!datum_) {
      NODELET_ERROR_STREAM("fix_to_map not started: " << error_);
    } else {
      pose_pub_ = nh.advertise<geometry_msgs::PoseWithCovarianceStamped>("gps/fix_map", 10);
      trail_pub_ = nh.advertise<visualization_msgs::Marker>("gps/trail", 1);
      sub_ = nh.subscribe("gps/fix", 20, &FixToMapNodelet::onFix, this);
    }
    timer_ = nh.createWallTimer(ros::WallDuration(1.0),
                                [this](const ros::WallTimerEvent&) { updater_->force_update(); });
  }

 private:
  void onFix(const sensor_msgs::NavSatFix::ConstPtr& fix) {
    if (fix->status.status < sensor_msgs::NavSatStatus::STATUS_FIX ||
        !std::isfinite(fix->latitude) || !std::isfinite(fix->longitude)) {
      ++rejected_;
      return;
    }
    const Eigen::Vector2d xy = datum_->wgs84ToMap({fix->latitude, fix->longitude});
    geometry_msgs::PoseWithCovarianceStamped p;
    p.header.stamp = fix->header.stamp;
    p.header.frame_id = frame_id_;
    p.pose.pose.position.x = xy.x();
    p.pose.pose.position.y = xy.y();
    p.pose.pose.orientation.w = 1.0;
    // NavSatFix covariance is ENU = map x, y, z (grid and true north differ by the
    // convergence, below a few degrees: negligible for a position covariance).
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c)
        p.pose.covariance[r * 6 + c] = fix->position_covariance[r * 3 + c];
    }
    for (int i = 3; i < 6; ++i) p.pose.covariance[i * 6 + i] = -1.0;  // orientation unknown
    pose_pub_.publish(p);
    ++converted_;
    trail_.push_back({xy, fix->status.status});
    while (static_cast<int>(trail_.size()) > trail_length_) trail_.pop_front();
    visualization_msgs::Marker m;
    m.header = p.header;
    m.ns = "gps_trail";
    m.type = visualization_msgs::Marker::POINTS;
    m.pose.orientation.w = 1.0;
    m.scale.x = m.scale.y = 0.15;
    for (const auto& t : trail_) {
      geometry_msgs::Point q;
      q.x = t.first.x();
      q.y = t.first.y();
      q.z = 0.1;
      m.points.push_back(q);
      std_msgs::ColorRGBA c;  // GBAS (RTK) blue, SBAS (DGPS) yellow, plain fix red
      c.a = 1.0f;
      c.r = t.second == sensor_msgs::NavSatStatus::STATUS_GBAS_FIX ? 0.1f : 1.0f;
      c.g = t.second == sensor_msgs::NavSatStatus::STATUS_FIX ? 0.1f : 0.8f;
      c.b = t.second == sensor_msgs::NavSatStatus::STATUS_GBAS_FIX ? 1.0f : 0.1f;
      m.colors.push_back(c);
    }
    trail_pub_.publish(m);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (!datum_) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, error_);
      return;
    }
    stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "converting");
    stat.add("converted", converted_);
    stat.add("rejected_no_fix", rejected_);
  }

  std::string frame_id_;
  int trail_length_ = 600;
  std::optional<UtmDatum> datum_;
  std::string error_;
  long converted_ = 0, rejected_ = 0;
  std::deque<std::pair<Eigen::Vector2d, int>> trail_;
  ros::Publisher pose_pub_, trail_pub_;
  ros::Subscriber sub_;
  ros::WallTimer timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
};

}  // namespace orchard_map

PLUGINLIB_EXPORT_CLASS(orchard_map::FixToMapNodelet, nodelet::Nodelet)
