// Simulator nodelet: steps the ROS-free Simulation against the wall clock times a factor,
// publishes /clock, the sensor topics as the real drivers would, ground truth, labels,
// faults and tf; in closed loop it obeys /drive/command. No simulation logic here.
#include <diagnostic_updater/diagnostic_updater.h>
#include <nav_msgs/Path.h>
#include <nodelet/nodelet.h>
#include <orchard_msgs/DriveCommand.h>
#include <orchard_msgs/SprayerState.h>
#include <orchard_msgs/ToolCommand.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Header.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <pluginlib/class_list_macros.hpp>

#include "orchard_common/data_file.hpp"
#include "orchard_sim/serial_emulation.hpp"
#include "ros_conversions.hpp"
#include "sim_io.hpp"

namespace orchard_sim {

class SimulatorNodelet : public nodelet::Nodelet {
 public:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string scenario_file, repo_root;
    pnh.param<std::string>("repo_root", repo_root, ".");
    pnh.param("realtime_factor", factor_, 4.0);
    pnh.param("closed_loop", closed_loop_, false);
    pnh.param("truth_tf", truth_tf_, true);
    pnh.param("shutdown_when_finished", shutdown_when_finished_, false);
    pnh.param("wait_for_subscriber", wait_for_subscriber_, false);
    pnh.param("end_with_mission", end_with_mission_, false);
    pnh.param("sprayer_timeout", sprayer_timeout_, 0.2);
    pnh.param<std::string>("sprayer_input", sprayer_input_, "stamped");
    pnh.param("sprayer_publishers", sprayer_publishers_,
              std::vector<std::string>{"/mission", "/mission_watchdog"});
    std::string lms200_pty, gnss_pty;
    pnh.param<std::string>("lms200_pty", lms200_pty, "");
    pnh.param<std::string>("gnss_pty", gnss_pty, "");
    orchard_drivers::lms200::Lms200Emulator::Options lms;
    pnh.param("lms200_preconfigured", lms.streaming, false);
    if (lms.streaming) {  // as the driver's configure:=false expects: 180 deg / 0.5 deg, mm
      lms.angle_deg = 180;
      lms.resolution_centideg = 50;
      lms.config = orchard_drivers::lms200::Configuration::defaults().forMillimetres8m();
      int baud = 500000;
      pnh.param("lms200_baud", baud, 500000);
      lms.baud = static_cast<unsigned>(baud);
    }
    int seed = -1;
    pnh.param("seed", seed, -1);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("orchard_sim");
    updater_->add("simulator", this, &SimulatorNodelet::diagnose);
    if (factor_ <= 0.0) {
      error_ = "parameter ~realtime_factor = " + std::to_string(factor_) + " must be > 0";
    } else if (!pnh.getParam("scenario", scenario_file) || scenario_file.empty()) {
      error_ = "parameter ~scenario is not set (path to a scenario YAML file)";
    } else {
      try {
        loaded_ = loadScenarioAndMap(scenario_file, repo_root, seed);
        sim_ = std::make_unique<Simulation>(loaded_.scenario, loaded_.map, params_, !closed_loop_);
        if (!lms200_pty.empty() || !gnss_pty.empty()) {
          serial_ = std::make_unique<SerialEmulation>(lms200_pty, gnss_pty, lms);
          NODELET_INFO_STREAM("serial emulation: LMS-200 on "
                              << (lms200_pty.empty() ? "-" : lms200_pty) << ", NMEA on "
                              << (gnss_pty.empty() ? "-" : gnss_pty));
        }
      } catch (const std::exception& e) {
        error_ = e.what();
      }
    }
    if (!sim_) {
      NODELET_ERROR_STREAM("simulator not started: " << error_);
    } else {
      advertise(nh);
      NODELET_INFO_STREAM("simulating " << scenario_file << " (seed " << loaded_.scenario.seed
                                        << ", " << (closed_loop_ ? "closed" : "open") << " loop, "
                                        << factor_ << "x real time)");
    }
    diag_timer_ = nh.createWallTimer(
        ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
  }

 private:
  void advertise(ros::NodeHandle& nh) {
    const Topics t;
    clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 10);
    scan_pub_ = nh.advertise<sensor_msgs::LaserScan>(t.scan, 20);
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>(t.cloud, 5);
    fix_pub_ = nh.advertise<sensor_msgs::NavSatFix>(t.fix, 20);
    status_pub_ = nh.advertise<orchard_msgs::GnssStatus>(t.gnss_status, 20);
    ticks_pub_ = nh.advertise<orchard_msgs::WheelTicks>(t.ticks, 50);
    steering_pub_ = nh.advertise<orchard_msgs::SteeringAngle>(t.steering, 50);
    imu_pub_ = nh.advertise<sensor_msgs::Imu>(t.imu, 100);
    truth_pub_ = nh.advertise<nav_msgs::Odometry>(t.truth, 50);
    label_pub_ = nh.advertise<orchard_msgs::SemanticState>(t.label, 50);
    faults_pub_ = nh.advertise<orchard_msgs::ActiveFaults>(t.faults, 50);
    tf_pub_ = nh.advertise<tf2_msgs::TFMessage>("/tf", 100);
    path_pub_ = nh.advertise<nav_msgs::Path>("sim/ground_truth_path", 1, true);
    if (serial_) {
      emulated_scan_pub_ = nh.advertise<sensor_msgs::LaserScan>("sim/emulated/scan", 20);
      emulated_fix_pub_ = nh.advertise<sensor_msgs::NavSatFix>("sim/emulated/gps/fix", 20);
      emulated_status_pub_ = nh.advertise<orchard_msgs::GnssStatus>("sim/emulated/gps/status", 20);
    }
    model_pub_ = nh.advertise<visualization_msgs::MarkerArray>("sim/tractor_model", 1, true);
    model_pub_.publish(tractorModel());
    if (closed_loop_) {
      cmd_sub_ = nh.subscribe(t.command, 10, &SimulatorNodelet::onCommand, this);
    }
    if (sprayer_input_ != "stamped" && sprayer_input_ != "bool") {
      NODELET_ERROR_STREAM("simulator: ~sprayer_input = '"
                           << sprayer_input_
                           << "': must be stamped or bool; the valve stays closed");
      sprayer_input_ = "none";
    }
    if (sprayer_input_ == "bool")
      sprayer_sub_ = nh.subscribe("implement/sprayer", 10, &SimulatorNodelet::onSprayer, this);
    if (sprayer_input_ == "stamped")
      sprayer_sub_ =
          nh.subscribe("implement/sprayer_command", 10, &SimulatorNodelet::onSprayerCommand, this);
    sprayer_pub_ = nh.advertise<orchard_msgs::SprayerState>("sim/sprayer", 50);
    // The episode ends 2 s after the mission supervisor says it finished (its heartbeat's
    // frame_id "finished"): the test bed's end of a run, nothing the stack relies on.
    if (end_with_mission_)
      heartbeat_sub_ = nh.subscribe<std_msgs::Header>(
          "mission/heartbeat", 10, [this](const std_msgs::Header::ConstPtr& h) {
            if (sim_ && h->frame_id == "finished" && mission_finished_at_ < 0.0)
              mission_finished_at_ = sim_->time();
          });
    t0_ = ros::Time(kSimEpoch);
    static_tf_.sendTransform(staticMounts(params_, frames_, t0_));
    wall_start_ = ros::WallTime::now();
    timer_ = nh.createWallTimer(ros::WallDuration(0.01), &SimulatorNodelet::onTimer, this);
  }

  void onCommand(const orchard_msgs::DriveCommand::ConstPtr& c) {
    sim_->setCommand(c->speed, c->steering_angle, sim_->time());
    ++commands_;
  }

  // The valve controller accepts commands from ~sprayer_publishers only (node names: the
  // mission supervisor and its watchdog); others are counted and logged, never applied.
  bool acceptedPublisher(const std::string& name) {
    if (sprayer_publishers_.empty() ||
        std::find(sprayer_publishers_.begin(), sprayer_publishers_.end(), name) !=
            sprayer_publishers_.end())
      return true;
    ++sprayer_rejected_;
    NODELET_WARN_STREAM_THROTTLE(5.0, "simulated valve: ignored a sprayer command from '"
                                          << name << "' (accepted: ~sprayer_publishers)");
    return false;
  }

  void onSprayer(const ros::MessageEvent<std_msgs::Bool const>& ev) {
    if (!sim_ || !acceptedPublisher(ev.getPublisherName())) return;
    sprayer_commanded_ = ev.getMessage()->data;
    sprayer_until_ = sim_->time() + sprayer_timeout_;
  }

  void onSprayerCommand(const ros::MessageEvent<orchard_msgs::ToolCommand const>& ev) {
    if (!sim_ || !acceptedPublisher(ev.getPublisherName())) return;
    const auto& c = *ev.getMessage();
    if (c.tool != "sprayer" || !(c.valid_for > 0.0f)) return;
    const double stamp = (c.header.stamp - t0_).toSec();
    if (stamp < sprayer_stamp_) return;  // older than the one applied
    sprayer_stamp_ = stamp;
    sprayer_commanded_ = c.on;
    sprayer_until_ = stamp + std::min<double>(c.valid_for, 1.0);
  }

  // The sprayer as a plant: a dead-man valve, open only while the last accepted command said
  // on and has not expired (stamped: stamp + valid_for; Bool: ~sprayer_timeout after
  // arrival, in simulated time), judged at the true pose.
  void publishSprayer(const Outgoing& msgs) {
    for (const auto& o : msgs.truth) {
      const double t = (o.header.stamp - t0_).toSec();
      orchard_msgs::SprayerState s;
      s.header = o.header;
      s.commanded = sprayer_commanded_;
      s.on = sprayer_commanded_ && t <= sprayer_until_;
      s.rejected_commands = sprayer_rejected_;
      const orchard_map::Point2 p(o.pose.pose.position.x, o.pose.pose.position.y);
      const orchard_map::Label l = loaded_.map->labelAt(p);
      s.allowed_here =
          loaded_.map->toolAllowedAt(p, "sprayer") &&
          (l == orchard_map::Label::kDenseTrees || l == orchard_map::Label::kSparseTrees ||
           l == orchard_map::Label::kEndOfRow);
      s.unsafe = s.on && !s.allowed_here;
      if (s.unsafe && !sprayer_unsafe_) ++sprayer_unsafe_events_;
      sprayer_unsafe_ = s.unsafe;
      s.unsafe_events = sprayer_unsafe_events_;
      sprayer_on_ = s.on;
      sprayer_pub_.publish(s);
    }
  }

  template <typename M>
  static void publishAll(const ros::Publisher& p, const std::vector<M>& msgs) {
    for (const auto& m : msgs) p.publish(m);
  }

  void onTimer(const ros::WallTimerEvent&) {
    // A recorder must see the run from t = 0: hold the clock until someone listens to the
    // ground truth, then give it a second to subscribe to everything else.
    if (wait_for_subscriber_ && !started_) {
      const ros::WallTime now = ros::WallTime::now();
      if (truth_pub_.getNumSubscribers() > 0 && subscribed_at_.isZero()) subscribed_at_ = now;
      const bool ready = !subscribed_at_.isZero() && (now - subscribed_at_).toSec() > 1.0;
      if (!ready && (now - wall_start_).toSec() < 30.0) {
        // Time stands at t = 0 meanwhile; a recorder waits for a valid /clock to subscribe.
        rosgraph_msgs::Clock clock;
        clock.clock = t0_;
        clock_pub_.publish(clock);
        return;
      }
      started_ = true;
      wall_start_ = now;
    }
    if (end_with_mission_ && mission_finished_at_ >= 0.0 && !finished_logged_ &&
        sim_->time() > mission_finished_at_ + 2.0) {
      finished_logged_ = true;
      NODELET_INFO_STREAM("mission finished at t = "
                          << mission_finished_at_ << " s: scenario finished at t = " << sim_->time()
                          << " s");
      if (shutdown_when_finished_) ros::requestShutdown();
    }
    if (sim_->finished()) {
      if (!finished_logged_) {
        finished_logged_ = true;
        NODELET_INFO_STREAM("scenario finished at t = " << sim_->time() << " s");
        if (shutdown_when_finished_) ros::requestShutdown();
      }
      return;
    }
    const double target = factor_ * (ros::WallTime::now() - wall_start_).toSec();
    Outgoing msgs;
    int steps = 0;
    if (serial_) serial_->poll();
    while (sim_->time() < target && !sim_->finished() && steps < 3000) {
      const SimOutputs& out = sim_->step();
      if (serial_) {  // the real drivers read these instead of our /scan and /gps/fix
        if (out.laser) serial_->onScan(*out.laser);
        serial_->advance(out.t);
        if (out.gps) {
          serial_->onFix(*out.gps, sim_->truth(), loaded_.map->datum(),
                         params_.gps.geoid_separation, kSimEpoch);
        }
      }
      convert(out, *sim_, *loaded_.map, frames_, t0_, truth_tf_, msgs);
      ++steps;
    }
    // With serial emulation the real drivers publish /scan and /gps/*; what the simulator
    // sent them goes to sim/emulated/* as the truth to compare the drivers with.
    if (serial_ && serial_->lms200()) {
      publishAll(emulated_scan_pub_, msgs.scans);
      msgs.scans.clear();
    }
    if (serial_ && serial_->gnss()) {
      publishAll(emulated_fix_pub_, msgs.fixes);
      publishAll(emulated_status_pub_, msgs.gnss_status);
      msgs.fixes.clear();
      msgs.gnss_status.clear();
    }
    if (steps == 0) return;
    if (sim_->time() + 0.5 < target) ++overruns_;  // cannot keep up with the factor
    rosgraph_msgs::Clock clock;
    clock.clock = t0_ + ros::Duration(sim_->time());
    clock_pub_.publish(clock);
    publishAll(scan_pub_, msgs.scans);
    publishAll(cloud_pub_, msgs.clouds);
    publishAll(fix_pub_, msgs.fixes);
    publishAll(status_pub_, msgs.gnss_status);
    publishAll(ticks_pub_, msgs.ticks);
    publishAll(steering_pub_, msgs.steering);
    publishAll(imu_pub_, msgs.imu);
    publishAll(truth_pub_, msgs.truth);
    publishAll(label_pub_, msgs.labels);
    publishAll(faults_pub_, msgs.faults);
    publishSprayer(msgs);
    if (!msgs.tf.empty()) {
      tf2_msgs::TFMessage tf;
      tf.transforms = msgs.tf;
      tf_pub_.publish(tf);
    }
    updatePath(msgs);
  }

  // Ground-truth path for rviz: a pose every 0.5 m, published once per simulated second.
  void updatePath(const Outgoing& msgs) {
    for (const auto& o : msgs.truth) {
      geometry_msgs::PoseStamped p;
      p.header = o.header;
      p.pose = o.pose.pose;
      if (path_.poses.empty() ||
          std::hypot(p.pose.position.x - path_.poses.back().pose.position.x,
                     p.pose.position.y - path_.poses.back().pose.position.y) >= 0.5) {
        path_.poses.push_back(p);
      }
    }
    if (sim_->time() - last_path_publish_ >= 1.0 && !path_.poses.empty()) {
      last_path_publish_ = sim_->time();
      path_.header.frame_id = frames_.map;
      path_.header.stamp = path_.poses.back().header.stamp;
      path_pub_.publish(path_);
    }
  }

  // A simple tractor body for rviz, in base_link (rear axle centre on the ground).
  visualization_msgs::MarkerArray tractorModel() const {
    visualization_msgs::MarkerArray arr;
    auto box = [&](int id, double x, double y, double z, double sx, double sy, double sz, float r,
                   float g, float b, int type) {
      visualization_msgs::Marker m;
      m.header.frame_id = frames_.base;
      m.ns = "tractor";
      m.id = id;
      m.type = type;
      m.frame_locked = true;
      m.pose.position.x = x;
      m.pose.position.y = y;
      m.pose.position.z = z;
      m.pose.orientation.w = 1.0;
      if (type == visualization_msgs::Marker::CYLINDER) {
        m.pose.orientation.x = std::sqrt(0.5);  // wheel axis along y
        m.pose.orientation.w = std::sqrt(0.5);
      }
      m.scale.x = sx;
      m.scale.y = sy;
      m.scale.z = sz;
      m.color.r = r;
      m.color.g = g;
      m.color.b = b;
      m.color.a = 1.0f;
      arr.markers.push_back(m);
    };
    const auto& tp = params_.tractor;
    const double rw = tp.rear_wheel_radius, half = tp.track_width / 2.0;
    box(0, tp.wheelbase / 2.0, 0.0, rw + 0.35, tp.wheelbase + 0.8, 1.0, 0.7, 0.85f, 0.1f, 0.1f,
        visualization_msgs::Marker::CUBE);  // body
    box(1, 0.1, 0.0, rw + 1.2, 1.0, 1.0, 1.1, 0.3f, 0.3f, 0.35f,
        visualization_msgs::Marker::CUBE);  // cab
    for (int side = -1, id = 2; side <= 1; side += 2) {
      box(id++, 0.0, side * half, rw, 2 * rw, 0.4, 2 * rw, 0.1f, 0.1f, 0.1f,
          visualization_msgs::Marker::CYLINDER);  // rear wheels
      box(id++, tp.wheelbase, side * (half - 0.1), 0.3, 0.6, 0.25, 0.6, 0.1f, 0.1f, 0.1f,
          visualization_msgs::Marker::CYLINDER);  // front wheels
    }
    return arr;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (!sim_) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, error_);
      return;
    }
    if (overruns_ > 0) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "slower than the realtime factor");
    } else {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK,
                   sim_->finished() ? "scenario finished" : "running");
    }
    stat.add("sim_time", sim_->time());
    stat.add("realtime_factor", factor_);
    stat.add("closed_loop", closed_loop_);
    stat.add("drive_commands", commands_);
    stat.add("overruns", overruns_);
    stat.add("sprayer_on", sprayer_on_);
    stat.add("sprayer_unsafe_events", sprayer_unsafe_events_);
    stat.add("sprayer_input", sprayer_input_);
    stat.add("sprayer_rejected_commands", sprayer_rejected_);
    if (serial_) {
      stat.add("lms200_streaming", serial_->scanner().streaming());
      stat.add("lms200_baud", serial_->scanner().baud());
      stat.add("lms200_scans_written", serial_->scansWritten());
      stat.add("nmea_fixes_written", serial_->fixesWritten());
      stat.add("serial_write_errors", serial_->writeErrors());
    }
  }

  SimulationParams params_;
  Frames frames_;
  LoadedScenario loaded_;
  std::unique_ptr<Simulation> sim_;
  std::unique_ptr<SerialEmulation> serial_;
  std::string error_;
  double factor_ = 4.0;
  bool closed_loop_ = false, truth_tf_ = true, shutdown_when_finished_ = false;
  bool finished_logged_ = false, end_with_mission_ = false;
  double mission_finished_at_ = -1.0;
  ros::Subscriber heartbeat_sub_;
  bool wait_for_subscriber_ = false, started_ = false;
  ros::WallTime subscribed_at_;
  long commands_ = 0, overruns_ = 0;
  double sprayer_timeout_ = 0.2, sprayer_until_ = -1e9, sprayer_stamp_ = -1e9;
  std::string sprayer_input_ = "stamped";
  std::vector<std::string> sprayer_publishers_;
  std::uint32_t sprayer_rejected_ = 0;
  bool sprayer_commanded_ = false, sprayer_on_ = false, sprayer_unsafe_ = false;
  std::uint32_t sprayer_unsafe_events_ = 0;
  ros::Subscriber sprayer_sub_;
  ros::Publisher sprayer_pub_;
  ros::Time t0_;
  ros::WallTime wall_start_;
  ros::Publisher clock_pub_, scan_pub_, cloud_pub_, fix_pub_, status_pub_, ticks_pub_,
      steering_pub_, imu_pub_, truth_pub_, label_pub_, faults_pub_, tf_pub_, path_pub_, model_pub_;
  ros::Publisher emulated_scan_pub_, emulated_fix_pub_, emulated_status_pub_;
  nav_msgs::Path path_;
  double last_path_publish_ = -1e9;
  ros::Subscriber cmd_sub_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  ros::WallTimer timer_, diag_timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
};

}  // namespace orchard_sim

PLUGINLIB_EXPORT_CLASS(orchard_sim::SimulatorNodelet, nodelet::Nodelet)
