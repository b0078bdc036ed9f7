// The mission watchdog (orchard_mission::Watchdog decides), run in a process and a launch of
// its own (launch/watchdog.launch, respawned). While it is tripped -- a lifeline silent (the
// mission supervisor's heartbeat, the localiser's heartbeat; any message type), or the
// estimated pose outside the geofence -- it commands at ~rate: stop on drive/command and
// cmd_vel, sprayer off on implement/sprayer (Bool) and implement/sprayer_command (stamped,
// orchard_msgs/ToolCommand), and says so on watchdog/stop (std_msgs/Bool, every check) and
// /diagnostics (ERROR with the reason). The mission supervisor obeys watchdog/stop while it
// lives; the valve and the drive have their own dead-man beside this.
// A broken ~config file or map is an error naming file, field and value; the watchdog then
// holds stop for good (it cannot know what to watch), it never falls back to defaults.
#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <orchard_msgs/DriveCommand.h>
#include <orchard_msgs/ToolCommand.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Header.h>
#include <topic_tools/shape_shifter.h>

#include <memory>
#include <optional>
#include <pluginlib/class_list_macros.hpp>

#include "orchard_map/orchard_map.hpp"
#include "orchard_mission/watchdog.hpp"
#include "tool_command.hpp"

namespace orchard_mission {

class WatchdogNodelet : public nodelet::Nodelet {
 public:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    // Safe outputs first: whatever fails below, the watchdog can still command stop.
    cmd_pub_ = nh.advertise<orchard_msgs::DriveCommand>("drive/command", 10);
    twist_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    sprayer_pub_ = nh.advertise<std_msgs::Bool>("implement/sprayer", 10);
    tool_pub_ = nh.advertise<orchard_msgs::ToolCommand>("implement/sprayer_command", 10);
    stop_pub_ = nh.advertise<std_msgs::Bool>("watchdog/stop", 10);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("orchard_mission");
    updater_->add("mission watchdog", this, &WatchdogNodelet::diagnose);
    diag_timer_ = nh.createWallTimer(
        ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
    double rate = 50.0;
    try {
      configure(pnh);
      rate = watchdog_->config().rate;
    } catch (const std::exception& e) {
      error_ = e.what();
      NODELET_ERROR_STREAM("watchdog: cannot start (" << error_ << "): holding stop, sprayer off");
    }
    if (watchdog_) {
      const auto& lines = watchdog_->config().lifelines;
      for (std::size_t i = 0; i < lines.size(); ++i) {
        const bool mission = lines[i].mission;
        subs_.push_back(nh.subscribe<topic_tools::ShapeShifter>(
            lines[i].topic, 20,
            [this, i, mission](const ros::MessageEvent<topic_tools::ShapeShifter const>& ev) {
              onLifeline(i, mission, ev);
            }));
      }
      if (watchdog_->config().geofence)
        subs_.push_back(
            nh.subscribe(watchdog_->config().pose_topic, 20, &WatchdogNodelet::onPose, this));
    }
    timer_ = nh.createTimer(ros::Duration(1.0 / rate), &WatchdogNodelet::onTimer, this);
  }

 private:
  void configure(ros::NodeHandle& pnh) {
    std::string config_file;
    pnh.param<std::string>("config", config_file,
                           ros::package::getPath("orchard_mission") + "/config/watchdog.yaml");
    WatchdogConfig config = WatchdogConfig::loadFile(config_file);
    std::optional<orchard_map::Geofence> fence;
    if (config.geofence) {
      std::string map_file;
      if (!pnh.getParam("map_file", map_file) || map_file.empty())
        throw std::invalid_argument(
            "parameter ~map_file is not set: the geofence (" + config_file +
            " geofence.enabled) needs the map; set it or disable the geofence there");
      fence.emplace(orchard_map::OrchardMap::loadFile(map_file), config.geofence_margin);
    }
    watchdog_.emplace(std::move(config), std::move(fence));
  }

  void onLifeline(std::size_t i, bool mission,
                  const ros::MessageEvent<topic_tools::ShapeShifter const>& ev) {
    bool finished = false;
    if (mission && ev.getConstMessage()->getDataType() == "std_msgs/Header")
      finished = ev.getConstMessage()->instantiate<std_msgs::Header>()->frame_id == "finished";
    // Arrival time on the ROS clock: a live publisher is what the lifeline proves. Before
    // the simulated /clock runs, time is 0 and nothing is measured.
    const ros::Time now = ros::Time::now();
    if (now.isZero()) return;
    watchdog_->heard(i, now.toSec(), finished);
  }

  void onPose(const nav_msgs::Odometry::ConstPtr& m) {
    watchdog_->pose({m->pose.pose.position.x, m->pose.pose.position.y});
  }

  void onTimer(const ros::TimerEvent&) {
    const ros::Time now = ros::Time::now();
    if (now.isZero()) return;  // the simulated clock has not started
    WatchdogStatus s;
    if (watchdog_) {
      s = watchdog_->check(now.toSec());
    } else {
      s.stop = true;
      s.reasons.push_back("not started: " + error_);
    }
    std_msgs::Bool stop;
    stop.data = s.stop;
    stop_pub_.publish(stop);
    // Logs stay readable: a trip is logged when it starts (WARN) and, if it lasts beyond
    // 0.5 s, as an ERROR; its release says how long it held. Short trips (a lifeline late by
    // a few checks on a loaded machine) are counted on /diagnostics and logged at most every
    // 10 s.
    if (s.stop && !tripped_) {
      ++trips_;
      tripped_at_ = now;
      long_trip_logged_ = false;
      if (s.expected_end)
        NODELET_INFO_STREAM(
            "watchdog: the mission had finished and its supervisor is gone: "
            "holding stop, sprayer off");
      else
        NODELET_WARN_STREAM_THROTTLE(
            10.0, "watchdog: stop, sprayer off: " << s.summary() << " (trip " << trips_ << ")");
    } else if (s.stop && !s.expected_end && !long_trip_logged_ &&
               (now - tripped_at_).toSec() > 0.5) {
      long_trip_logged_ = true;
      ++long_trips_;
      NODELET_ERROR_STREAM("watchdog: holding stop, sprayer off for " << (now - tripped_at_).toSec()
                                                                      << " s: " << s.summary());
    } else if (!s.stop && tripped_) {
      if (long_trip_logged_)
        NODELET_WARN_STREAM("watchdog: released after "
                            << (now - tripped_at_).toSec()
                            << " s: lifelines back, inside the geofence");
    }
    tripped_ = s.stop;
    status_ = s;
    if (!s.stop) return;
    orchard_msgs::DriveCommand c;
    c.header.stamp = now;
    c.header.frame_id = "base_link";
    c.speed = 0.0;
    c.reduced_engine_rpm = true;
    cmd_pub_.publish(c);
    twist_pub_.publish(geometry_msgs::Twist());
    std_msgs::Bool off;
    off.data = false;
    sprayer_pub_.publish(off);
    tool_pub_.publish(sprayerCommand(now, false, 1.0, "watchdog: " + s.summary()));
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (status_.stop && status_.expected_end) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "mission finished: holding stop");
    } else if (status_.stop) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "stopping: " + status_.summary());
    } else if (watchdog_) {
      bool all = true;
      for (std::size_t i = 0; i < watchdog_->config().lifelines.size(); ++i)
        all = all && watchdog_->heardOnce(i);
      if (all)
        stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "all lifelines alive");
      else
        stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "not every lifeline heard yet");
    }
    stat.add("trips", trips_);
    stat.add("trips longer than 0.5 s", long_trips_);
    if (!watchdog_) return;
    const double now = ros::Time::now().toSec();
    for (std::size_t i = 0; i < watchdog_->config().lifelines.size(); ++i) {
      const Lifeline& l = watchdog_->config().lifelines[i];
      stat.add(
          l.name + " (" + l.topic + ") silent for (s)",
          watchdog_->heardOnce(i) ? std::to_string(watchdog_->silence(i, now)) : "never heard");
      stat.add(l.name + " timeout (s)", l.timeout);
    }
    stat.add("geofence margin (m)", watchdog_->config().geofence
                                        ? std::to_string(watchdog_->config().geofence_margin)
                                        : "off");
  }

  std::optional<Watchdog> watchdog_;
  std::string error_;
  WatchdogStatus status_;
  bool tripped_ = false;
  ros::Time tripped_at_;
  bool long_trip_logged_ = false;
  long trips_ = 0, long_trips_ = 0;
  ros::Publisher cmd_pub_, twist_pub_, sprayer_pub_, tool_pub_, stop_pub_;
  std::vector<ros::Subscriber> subs_;
  ros::Timer timer_;
  ros::WallTimer diag_timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
};

}  // namespace orchard_mission

PLUGINLIB_EXPORT_CLASS(orchard_mission::WatchdogNodelet, nodelet::Nodelet)
