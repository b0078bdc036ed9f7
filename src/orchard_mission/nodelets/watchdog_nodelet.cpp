// Watchdog of the mission supervisor, run as its own process (a standalone nodelet): when
// the supervisor's heartbeat (mission/heartbeat, every tick) is older than ~timeout, it
// commands stop on drive/command and sprayer off on implement/sprayer at ~rate until the
// heartbeat comes back, and reports ERROR on /diagnostics. The implement and the drive
// controller have their own dead-man (no fresh command -> off / stop); this is the second
// barrier and the one that makes a dead supervisor visible. A supervisor whose mission has
// finished says so in its heartbeat (frame_id "finished"); when it then exits (launch's
// ~shutdown_when_finished), the watchdog still holds stop and sprayer off, but reports it
// as the expected end (INFO, diagnostics OK), not as a dead supervisor.
#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/Twist.h>
#include <nodelet/nodelet.h>
#include <orchard_msgs/DriveCommand.h>
#include <ros/ros.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Header.h>

#include <memory>
#include <pluginlib/class_list_macros.hpp>

namespace orchard_mission {

class WatchdogNodelet : public nodelet::Nodelet {
 public:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param("timeout", timeout_, 0.3);
    pnh.param("rate", rate_, 50.0);
    if (!(timeout_ > 0.0) || !(rate_ > 0.0)) {
      NODELET_ERROR_STREAM("watchdog: ~timeout = " << timeout_ << " and ~rate = " << rate_
                                                   << " must be > 0; using 0.3 s and 50 Hz");
      timeout_ = 0.3;
      rate_ = 50.0;
    }
    cmd_pub_ = nh.advertise<orchard_msgs::DriveCommand>("drive/command", 10);
    twist_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    sprayer_pub_ = nh.advertise<std_msgs::Bool>("implement/sprayer", 10);
    sub_ = nh.subscribe("mission/heartbeat", 10, &WatchdogNodelet::onHeartbeat, this);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("orchard_mission");
    updater_->add("mission watchdog", this, &WatchdogNodelet::diagnose);
    timer_ = nh.createTimer(ros::Duration(1.0 / rate_), &WatchdogNodelet::onTimer, this);
    diag_timer_ = nh.createWallTimer(
        ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
  }

 private:
  void onHeartbeat(const std_msgs::Header::ConstPtr& m) {
    last_ = ros::Time::now();
    finished_ = m->frame_id == "finished";
    if (tripped_) NODELET_WARN("watchdog: mission supervisor heartbeat is back");
    tripped_ = false;
  }

  void onTimer(const ros::TimerEvent&) {
    const ros::Time now = ros::Time::now();
    if (last_.isZero()) return;  // never saw a supervisor: the drive's own dead-man holds
    if ((now - last_).toSec() <= timeout_) return;
    if (!tripped_) {
      ++trips_;
      if (finished_)
        NODELET_INFO_STREAM(
            "watchdog: the mission had finished and its supervisor is gone: "
            "holding stop, sprayer off");
      else
        NODELET_ERROR_STREAM("watchdog: no heartbeat of the mission supervisor for "
                             << (now - last_).toSec() << " s: stop, sprayer off");
    }
    tripped_ = true;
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
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (tripped_ && finished_) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "mission finished: holding stop");
    } else if (tripped_) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "mission supervisor dead: stopping");
    } else if (last_.isZero()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no heartbeat seen yet");
    } else {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "supervisor alive");
    }
    stat.add("timeout (s)", timeout_);
    stat.add("trips", trips_);
  }

  double timeout_ = 0.3, rate_ = 50.0;
  bool tripped_ = false, finished_ = false;
  long trips_ = 0;
  ros::Time last_;
  ros::Publisher cmd_pub_, twist_pub_, sprayer_pub_;
  ros::Subscriber sub_;
  ros::Timer timer_;
  ros::WallTimer diag_timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
};

}  // namespace orchard_mission

PLUGINLIB_EXPORT_CLASS(orchard_mission::WatchdogNodelet, nodelet::Nodelet)
