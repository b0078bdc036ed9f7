// NMEA 0183 GNSS nodelet: owns the serial line (open, reconnect), splits and parses NMEA
// through the ROS-free core and publishes /gps/fix (NavSatFix of the antenna, ellipsoidal
// altitude, covariance from GST or from quality and HDOP), /gps/status (GnssStatus: the GGA
// quality as received), /gps/vel (TwistStamped, ENU) and /gps/time_reference. Drop-in for
// nmea_navsat_driver's fix/vel/time_reference. /diagnostics: rates, checksum errors,
// malformed and over-long lines, quality, satellites, reconnects.
#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/TwistStamped.h>
#include <nodelet/nodelet.h>
#include <orchard_msgs/GnssStatus.h>
#include <ros/ros.h>
#include <sensor_msgs/NavSatFix.h>
#include <sensor_msgs/TimeReference.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <mutex>
#include <pluginlib/class_list_macros.hpp>
#include <thread>

#include "orchard_drivers/gnss_fix.hpp"
#include "orchard_drivers/serial_port.hpp"

namespace orchard_drivers {

namespace {
double steadyNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

class GnssNodelet : public nodelet::Nodelet {
 public:
  ~GnssNodelet() override {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("port", port_name_, "/dev/ttyUSB1");
    pnh.param<std::string>("frame_id", frame_id_, "gps_antenna");
    pnh.param("baud", baud_, 115200);
    pnh.param("reconnect_period", reconnect_period_, 1.0);
    pnh.param("time_offset", time_offset_, 0.0);
    double gst_age = 1.5;
    pnh.param("gst_max_age", gst_age, 1.5);
    if (!SerialPort::supportedBaud(baud_)) {
      error_ = "parameter ~baud = " + std::to_string(baud_) +
               ": not a supported rate (9600 ... 115200, 230400, 460800, 500000)";
    } else if (!(reconnect_period_ > 0.0)) {
      error_ =
          "parameter ~reconnect_period = " + std::to_string(reconnect_period_) + ": must be > 0";
    } else if (!(gst_age >= 0.0)) {
      error_ = "parameter ~gst_max_age = " + std::to_string(gst_age) + ": must be >= 0";
    }
    assembler_ = gnss::FixAssembler(gst_age);
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("NMEA GNSS on " + port_name_);
    updater_->add("gnss", this, &GnssNodelet::diagnose);
    diag_timer_ = nh.createWallTimer(
        ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
    if (!error_.empty()) {
      NODELET_ERROR_STREAM("GNSS driver not started: " << error_);
      return;
    }
    fix_pub_ = nh.advertise<sensor_msgs::NavSatFix>("gps/fix", 10);
    status_pub_ = nh.advertise<orchard_msgs::GnssStatus>("gps/status", 10);
    vel_pub_ = nh.advertise<geometry_msgs::TwistStamped>("gps/vel", 10);
    time_pub_ = nh.advertise<sensor_msgs::TimeReference>("gps/time_reference", 10);
    link_ = std::make_unique<ReconnectingPort>(port_name_, baud_, reconnect_period_);
    running_ = true;
    thread_ = std::thread([this] { loop(); });
  }

 private:
  void loop() {
    std::vector<std::uint8_t> buf;
    while (running_ && ros::ok()) {
      buf.clear();
      const auto event = link_->poll(buf, 50, steadyNow());
      const ros::Time received = ros::Time::now();
      std::lock_guard<std::mutex> lock(mutex_);
      if (event == ReconnectingPort::Event::kOpened) {
        splitter_.reset();
        NODELET_INFO_STREAM("GNSS: " << port_name_ << " open at " << baud_ << " baud");
      } else if (event == ReconnectingPort::Event::kLost) {
        NODELET_WARN_STREAM("GNSS: " << port_name_ << " " << link_->problem() << ", reconnecting");
      } else if (event == ReconnectingPort::Event::kData) {
        for (const std::string& line :
             splitter_.feed(reinterpret_cast<const char*>(buf.data()), buf.size())) {
          const nmea::ParseResult r = parser_.parse(line);
          if (!r.sentence) {
            if (!r.error.empty()) last_bad_line_ = r.error;
            continue;
          }
          if (auto f = assembler_.onSentence(*r.sentence)) publish(*f, received);
        }
      }
    }
  }

  void publish(const gnss::Fix& f, const ros::Time& received) {
    const ros::Time stamp =
        received.toSec() > time_offset_ ? received - ros::Duration(time_offset_) : received;
    sensor_msgs::NavSatFix fix;
    fix.header.stamp = stamp;
    fix.header.frame_id = frame_id_;
    fix.status.status = static_cast<std::int8_t>(f.status);
    fix.status.service = sensor_msgs::NavSatStatus::SERVICE_GPS;
    fix.latitude = f.latitude_deg;
    fix.longitude = f.longitude_deg;
    fix.altitude = f.altitude_m;
    if (f.status == gnss::NavStatus::kNoFix) {
      fix.position_covariance_type = sensor_msgs::NavSatFix::COVARIANCE_TYPE_UNKNOWN;
    } else {
      for (int i = 0; i < 9; ++i) fix.position_covariance[i] = f.covariance[i];
      fix.position_covariance_type = f.covariance_from_gst
                                         ? sensor_msgs::NavSatFix::COVARIANCE_TYPE_DIAGONAL_KNOWN
                                         : sensor_msgs::NavSatFix::COVARIANCE_TYPE_APPROXIMATED;
    }
    fix_pub_.publish(fix);
    orchard_msgs::GnssStatus st;
    st.header = fix.header;
    st.quality = f.quality;
    st.satellites = static_cast<std::uint8_t>(std::max(0, std::min(255, f.satellites)));
    st.hdop = static_cast<float>(f.hdop);
    st.sigma_lat = static_cast<float>(f.sigma_lat_m);
    st.sigma_lon = static_cast<float>(f.sigma_lon_m);
    st.sigma_alt = static_cast<float>(f.sigma_alt_m);
    status_pub_.publish(st);
    if (auto v = assembler_.velocity()) {
      geometry_msgs::TwistStamped tw;
      tw.header = fix.header;
      const double c = std::isfinite(v->course_true_deg) ? v->course_true_deg * M_PI / 180.0 : 0.0;
      tw.twist.linear.x = v->speed_mps * std::sin(c);  // east
      tw.twist.linear.y = v->speed_mps * std::cos(c);  // north
      vel_pub_.publish(tw);
    }
    if (std::isfinite(f.utc_time_s)) {
      sensor_msgs::TimeReference tr;
      tr.header.stamp = stamp;
      tr.header.frame_id = frame_id_;
      tr.time_ref = ros::Time(f.utc_time_s);  // seconds of the UTC day (GGA carries no date)
      tr.source = "gga";
      time_pub_.publish(tr);
    }
    last_ = f;
    ++fixes_;
    stamps_.push_back(received.toSec());
    while (stamps_.size() > 100) stamps_.pop_front();
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (!error_.empty()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, error_);
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    double rate = 0.0;
    if (stamps_.size() > 1 && ros::Time::now().toSec() - stamps_.back() < 3.0) {
      rate = (stamps_.size() - 1) / (stamps_.back() - stamps_.front());
    }
    if (!link_->isOpen()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR,
                   "port " + port_name_ + " not open: " + link_->problem());
    } else if (rate == 0.0) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no fixes");
    } else if (last_ && last_->status == gnss::NavStatus::kNoFix) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "receiver has no fix");
    } else {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "fixes");
    }
    const auto& p = parser_.stats();
    const auto& s = splitter_.stats();
    stat.add("port", port_name_);
    stat.add("fix_rate_hz", rate);
    stat.add("fixes", fixes_);
    stat.add("quality", last_ ? static_cast<int>(last_->quality) : -1);
    stat.add("satellites", last_ ? last_->satellites : 0);
    stat.add("sentences", p.sentences);
    stat.add("checksum_errors", p.checksum_errors);
    stat.add("checksum_missing", p.checksum_missing);
    stat.add("malformed", p.malformed);
    stat.add("unsupported", p.unsupported);
    stat.add("overlong_lines", s.overlong_lines);
    stat.add("garbage_bytes", s.garbage_bytes);
    stat.add("last_bad_line", last_bad_line_);
    stat.add("reconnects", link_->reconnects());
  }

  std::string port_name_, frame_id_, error_, last_bad_line_;
  int baud_ = 115200;
  double reconnect_period_ = 1.0, time_offset_ = 0.0;
  std::unique_ptr<ReconnectingPort> link_;
  nmea::LineSplitter splitter_;
  nmea::Parser parser_;
  gnss::FixAssembler assembler_;
  std::optional<gnss::Fix> last_;
  std::mutex mutex_;
  std::atomic<bool> running_{false};
  std::thread thread_;
  std::uint64_t fixes_ = 0;
  std::deque<double> stamps_;
  ros::Publisher fix_pub_, status_pub_, vel_pub_, time_pub_;
  ros::WallTimer diag_timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
};

}  // namespace orchard_drivers

PLUGINLIB_EXPORT_CLASS(orchard_drivers::GnssNodelet, nodelet::Nodelet)
