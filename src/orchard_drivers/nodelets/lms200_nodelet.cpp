// SICK LMS-200 nodelet: owns the serial line (open, reconnect when the device vanishes),
// feeds the ROS-free Lms200Driver and publishes its scans as sensor_msgs/LaserScan
// (REP-117: no return +Inf, invalid NaN), stamped at the first beam. /diagnostics: state,
// scan rate, CRC errors, resyncs, garbage bytes, timeouts, NAKs, restarts, reconnects.
#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <mutex>
#include <pluginlib/class_list_macros.hpp>
#include <thread>

#include "orchard_drivers/lms200_driver.hpp"
#include "orchard_drivers/serial_port.hpp"

namespace orchard_drivers {

namespace {
double steadyNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

class Lms200Nodelet : public nodelet::Nodelet {
 public:
  ~Lms200Nodelet() override {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("port", port_name_, "/dev/ttyUSB0");
    pnh.param<std::string>("frame_id", frame_id_, "laser");
    int baud = 500000, angle = 180;
    double resolution = 0.5;
    pnh.param("baud", baud, 500000);
    pnh.param("configure", config_.configure, true);
    pnh.param("angle", angle, 180);
    pnh.param("resolution", resolution, 0.5);
    pnh.param<std::string>("password", config_.password, "SICK_LMS");
    pnh.param("reconnect_period", reconnect_period_, 1.0);
    pnh.param("time_offset", time_offset_, 0.0);
    config_.baud = baud > 0 ? static_cast<unsigned>(baud) : 0u;
    config_.angle_deg = angle > 0 ? static_cast<unsigned>(angle) : 0u;
    config_.resolution_centideg = static_cast<unsigned>(std::lround(resolution * 100.0));
    error_ = lms200::validate(config_);
    if (!error_.empty()) error_ = "parameter ~" + error_;
    if (error_.empty() && !(reconnect_period_ > 0.0)) {
      error_ =
          "parameter ~reconnect_period = " + std::to_string(reconnect_period_) + ": must be > 0";
    }

    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("SICK LMS-200 on " + port_name_);
    updater_->add("lms200", this, &Lms200Nodelet::diagnose);
    diag_timer_ = nh.createWallTimer(
        ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
    if (!error_.empty()) {
      NODELET_ERROR_STREAM("LMS-200 driver not started: " << error_);
      return;
    }
    driver_ = std::make_unique<lms200::Lms200Driver>(config_);
    scan_pub_ = nh.advertise<sensor_msgs::LaserScan>("scan", 10);
    link_ = std::make_unique<ReconnectingPort>(port_name_, static_cast<int>(config_.baud),
                                               reconnect_period_);
    running_ = true;
    thread_ = std::thread([this] { loop(); });
  }

 private:
  void execute(const std::vector<lms200::Action>& actions) {
    for (const auto& a : actions) {
      if (a.type == lms200::Action::Type::kSetBaud) {
        link_->port().setBaud(static_cast<int>(a.baud));
      } else if (link_->port().write(a.bytes, 200) != IoStatus::kOk) {
        ++write_errors_;
      }
    }
  }

  void loop() {
    std::vector<std::uint8_t> buf;
    std::vector<lms200::DecodedScan> scans;
    while (running_ && ros::ok()) {
      buf.clear();
      // Opened at the target rate; the driver switches the rate as its dialogue needs.
      const auto event = link_->poll(buf, 20, steadyNow());
      std::lock_guard<std::mutex> lock(mutex_);
      if (event == ReconnectingPort::Event::kWaiting) continue;
      if (event == ReconnectingPort::Event::kOpened) {
        NODELET_INFO_STREAM("LMS-200: " << port_name_ << " open");
        execute(driver_->start(steadyNow()));
        continue;
      }
      if (event == ReconnectingPort::Event::kLost) {
        NODELET_WARN_STREAM("LMS-200: " << port_name_ << " " << link_->problem()
                                        << ", reconnecting");
        continue;
      }
      if (event == ReconnectingPort::Event::kData) {
        scans.clear();
        execute(driver_->onBytes(buf.data(), buf.size(), steadyNow(), scans));
        const ros::Time received = ros::Time::now();
        for (const auto& s : scans) publish(s, received);
      }
      execute(driver_->onTick(steadyNow()));
    }
  }

  void publish(const lms200::DecodedScan& d, const ros::Time& received) {
    const auto& v = d.values;
    sensor_msgs::LaserScan s;
    const double age = d.age_s + time_offset_;
    s.header.stamp = received.toSec() > age ? received - ros::Duration(age) : received;
    s.header.frame_id = frame_id_;
    s.angle_min = static_cast<float>(v.first_angle_rad);
    s.angle_increment = static_cast<float>(v.angle_increment_rad);
    s.angle_max =
        static_cast<float>(v.first_angle_rad + v.angle_increment_rad * (v.ranges_m.size() - 1));
    s.time_increment = static_cast<float>(v.angle_increment_rad / (2.0 * M_PI) / 75.0);
    s.scan_time = static_cast<float>(v.resolution_centideg < 100 ? 1.0 / 37.5 : 1.0 / 75.0);
    s.range_min = 0.0f;
    // Largest distance before the special codes: 8182 units (mm: 8.182 m, cm: 81.82 m).
    s.range_max = v.unit == lms200::Unit::kMillimetre ? 8.182f : 81.82f;
    s.ranges = v.ranges_m;
    scan_pub_.publish(s);
    stamps_.push_back(received.toSec());
    while (stamps_.size() > 200) stamps_.pop_front();
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (!error_.empty()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, error_);
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    const auto& s = driver_->stats();
    const auto& d = driver_->decoderStats();
    double rate = 0.0;
    if (stamps_.size() > 1 && ros::Time::now().toSec() - stamps_.back() < 2.0) {
      rate = (stamps_.size() - 1) / (stamps_.back() - stamps_.front());
    }
    if (!link_->isOpen()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                   "port " + port_name_ + " not open: " + link_->problem());
    } else if (driver_->state() != lms200::DriverState::kStreaming || rate == 0.0) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   std::string("no scans: ") + lms200::stateName(driver_->state()));
    } else {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "streaming");
    }
    stat.add("state", lms200::stateName(driver_->state()));
    stat.add("port", port_name_);
    stat.add("baud", driver_->baud());
    stat.add("scan_rate_hz", rate);
    stat.add("scans", s.scans);
    stat.add("crc_errors", d.crc_errors);
    stat.add("resyncs", d.resyncs);
    stat.add("garbage_bytes", d.garbage_bytes);
    stat.add("length_errors", d.length_errors);
    stat.add("bad_telegrams", s.bad_telegrams);
    stat.add("timeouts", s.timeouts);
    stat.add("naks", s.naks);
    stat.add("dialogue_restarts", s.restarts);
    stat.add("reconnects", link_->reconnects());
    stat.add("write_errors", write_errors_);
  }

  std::string port_name_, frame_id_, error_;
  lms200::DriverConfig config_;
  double reconnect_period_ = 1.0, time_offset_ = 0.0;
  std::unique_ptr<lms200::Lms200Driver> driver_;
  std::unique_ptr<ReconnectingPort> link_;
  std::mutex mutex_;
  std::atomic<bool> running_{false};
  std::thread thread_;
  std::uint64_t write_errors_ = 0;
  std::deque<double> stamps_;
  ros::Publisher scan_pub_;
  ros::WallTimer diag_timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
};

}  // namespace orchard_drivers

PLUGINLIB_EXPORT_CLASS(orchard_drivers::Lms200Nodelet, nodelet::Nodelet)
