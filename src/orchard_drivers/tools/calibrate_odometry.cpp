// calibrate_odometry --bag BAG --out FILE [--lever-arm X,Y] [--params FILE]
//
// Odometry calibration before a mission: reads a drive recorded with RTK-GPS (/wheel/ticks
// orchard_msgs/WheelTicks, /steering/angle orchard_msgs/SteeringAngle, /imu/data
// sensor_msgs/Imu, /gps/fix sensor_msgs/NavSatFix with /gps/status orchard_msgs/GnssStatus
// for the RTK quality), converts the fixes to a local metric frame (GeographicLib's
// LocalCartesian at the first fix: east, north), estimates the encoder scale, the steering
// offset and the gyro bias (orchard_drivers/odometry_calibration.hpp), prints them with
// their standard errors and writes the parameter YAML the odometry nodelet loads.
// --lever-arm: the antenna in base_link (x forward, y left), m (the simulated tractor's is
// 0.3,0). --params: the nominal geometry (default: the built-in simulated tractor).
// Exit status: 0 done, 1 bad data (missing topics, not enough RTK fixes...), 2 usage.
#include <orchard_msgs/GnssStatus.h>
#include <orchard_msgs/SteeringAngle.h>
#include <orchard_msgs/WheelTicks.h>
#include <ros/time.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/NavSatFix.h>
#include <unistd.h>
#include <GeographicLib/LocalCartesian.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "orchard_common/data_file.hpp"
#include "orchard_drivers/odometry_calibration.hpp"

namespace {

int usage(const std::string& msg) {
  if (!msg.empty()) std::cerr << "calibrate_odometry: " << msg << "\n";
  std::cerr << "usage: calibrate_odometry --bag BAG --out FILE [--lever-arm X,Y] "
               "[--params FILE]\n";
  return 2;
}

class Progress {
 public:
  explicit Progress(std::size_t total) : total_(total == 0 ? 1 : total), tty_(isatty(2) != 0) {}
  void update(std::size_t done) {
    const int pct = static_cast<int>(100 * done / total_);
    if (tty_) {
      if (pct == last_) return;
      const int bar = pct * 40 / 100;
      std::cerr << "\rreading bag [" << std::string(bar, '#') << std::string(40 - bar, ' ') << "] "
                << pct << " %" << std::flush;
    } else {
      if (pct / 10 == last_ / 10 && last_ >= 0) return;  // a line per 10 %
      std::cerr << "reading bag: " << pct / 10 * 10 << " %\n";
    }
    last_ = pct;
  }
  void finish() {
    if (tty_) std::cerr << "\n";
  }

 private:
  std::size_t total_;
  bool tty_;
  int last_ = -1;
};

}  // namespace

int main(int argc, char** argv) {
  std::string bag_path, out_path, params_path;
  Eigen::Vector2d lever(0.0, 0.0);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::optional<std::string> {
      if (i + 1 >= argc) return std::nullopt;
      return std::string(argv[++i]);
    };
    if (a == "--bag" || a == "--out" || a == "--lever-arm" || a == "--params") {
      const auto v = next();
      if (!v) return usage(a + " needs a value");
      if (a == "--bag") bag_path = *v;
      if (a == "--out") out_path = *v;
      if (a == "--params") params_path = *v;
      if (a == "--lever-arm") {
        double x = 0.0, y = 0.0;
        char comma = 0, extra = 0;
        std::istringstream s(*v);
        if (!(s >> x >> comma >> y) || comma != ',' || (s >> extra) || !std::isfinite(x) ||
            !std::isfinite(y) || std::hypot(x, y) > 20.0) {
          return usage("--lever-arm " + *v + ": expected X,Y in metres (|l| <= 20 m)");
        }
        lever = {x, y};
      }
    } else if (a == "-h" || a == "--help") {
      usage("");
      return 0;
    } else {
      return usage("unknown argument " + a);
    }
  }
  if (bag_path.empty() || out_path.empty()) return usage("--bag and --out are required");

  orchard_drivers::OdometryParameters nominal;
  try {
    if (!params_path.empty()) nominal = orchard_drivers::loadOdometryParameters(params_path);
  } catch (const std::exception& e) {
    std::cerr << "calibrate_odometry: " << e.what() << "\n";
    return 1;
  }

  orchard_drivers::CalibrationInput in;
  in.lever_arm = lever;
  try {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Read);
    const std::map<std::string, std::string> needed = {
        {"/wheel/ticks", "orchard_msgs/WheelTicks"},
        {"/steering/angle", "orchard_msgs/SteeringAngle"},
        {"/imu/data", "sensor_msgs/Imu"},
        {"/gps/fix", "sensor_msgs/NavSatFix"},
        {"/gps/status", "orchard_msgs/GnssStatus"}};
    std::map<std::string, std::string> found;
    {
      rosbag::View all(bag);
      for (const auto* c : all.getConnections()) found[c->topic] = c->datatype;
    }
    std::vector<std::string> problems;
    for (const auto& [topic, type] : needed) {
      const auto it = found.find(topic);
      if (it == found.end()) {
        problems.push_back(topic + " (" + type + ") missing");
      } else if (it->second != type) {
        problems.push_back(topic + " is " + it->second + ", expected " + type);
      }
    }
    if (!problems.empty()) {
      std::cerr << "calibrate_odometry: " << bag_path << " cannot be used:\n";
      for (const auto& p : problems) std::cerr << "  " << p << "\n";
      std::cerr << "  (a calibration drive needs encoder ticks, steering angle, gyro and "
                   "RTK-GPS fixes with their status)\n";
      return 1;
    }
    std::vector<std::string> topics;
    for (const auto& kv : needed) topics.push_back(kv.first);
    rosbag::View view(bag, rosbag::TopicQuery(topics));
    Progress progress(view.size());
    std::size_t done = 0;
    struct Fix {
      double t, lat, lon, alt;
    };
    std::vector<Fix> fixes;
    std::map<std::uint64_t, int> quality;  // by stamp (ns)
    for (const rosbag::MessageInstance& m : view) {
      progress.update(++done);
      if (auto w = m.instantiate<orchard_msgs::WheelTicks>()) {
        in.encoders.push_back({w->header.stamp.toSec(), w->left, w->right});
      } else if (auto s = m.instantiate<orchard_msgs::SteeringAngle>()) {
        in.steering.push_back({s->header.stamp.toSec(), s->angle});
      } else if (auto g = m.instantiate<sensor_msgs::Imu>()) {
        in.gyro.push_back({g->header.stamp.toSec(), g->angular_velocity.z});
      } else if (auto f = m.instantiate<sensor_msgs::NavSatFix>()) {
        if (f->status.status >= sensor_msgs::NavSatStatus::STATUS_FIX &&
            std::isfinite(f->latitude) && std::isfinite(f->longitude)) {
          fixes.push_back({f->header.stamp.toSec(), f->latitude, f->longitude, f->altitude});
        }
      } else if (auto st = m.instantiate<orchard_msgs::GnssStatus>()) {
        quality[st->header.stamp.toNSec()] = st->quality;
      }
    }
    progress.finish();
    if (fixes.empty()) {
      std::cerr << "calibrate_odometry: " << bag_path << ": no valid GPS fix on /gps/fix\n";
      return 1;
    }
    // The quality of each fix: the status with the same stamp (the GNSS driver and the
    // simulator stamp both with the GGA time), else the nearest within 50 ms.
    const GeographicLib::LocalCartesian local(fixes.front().lat, fixes.front().lon,
                                              fixes.front().alt);
    long unmatched = 0;
    for (const auto& f : fixes) {
      const auto ns = static_cast<std::uint64_t>(std::llround(f.t * 1e9));
      int q = -1;
      auto it = quality.lower_bound(ns > 50000000ULL ? ns - 50000000ULL : 0);
      std::uint64_t best = 50000001ULL;
      for (; it != quality.end() && it->first <= ns + 50000000ULL; ++it) {
        const std::uint64_t d = it->first > ns ? it->first - ns : ns - it->first;
        if (d < best) {
          best = d;
          q = it->second;
        }
      }
      if (q < 0) {
        ++unmatched;
        continue;
      }
      double x = 0.0, y = 0.0, z = 0.0;
      local.Forward(f.lat, f.lon, f.alt, x, y, z);
      in.gps.push_back({f.t, x, y, q});
    }
    if (unmatched > 0) {
      std::cerr << "calibrate_odometry: " << unmatched
                << " fixes without a /gps/status within 50 ms (not used)\n";
    }
  } catch (const rosbag::BagException& e) {
    std::cerr << "calibrate_odometry: " << bag_path << ": " << e.what() << "\n";
    return 1;
  }

  orchard_drivers::CalibrationResult r;
  try {
    r = orchard_drivers::calibrateOdometry(in, nominal);
  } catch (const std::exception& e) {
    std::cerr << "calibrate_odometry: " << bag_path << ": " << e.what() << "\n";
    return 1;
  }
  std::printf(
      "calibration from %s (%.1f s, %ld RTK-fixed fixes, %ld others, %ld/%ld straight "
      "windows, lever arm %.3f,%.3f m)\n",
      bag_path.c_str(), r.duration, r.rtk_fixes, r.other_fixes, r.straight_windows, r.windows,
      lever.x(), lever.y());
  auto line = [](const char* name, const orchard_drivers::Estimate& e, const char* unit) {
    std::printf("  %-16s %12.6f +- %.6f %-6s (%ld rows: %s)\n", name, e.value, e.std_error, unit,
                e.samples, e.method.c_str());
  };
  line("encoder_scale", r.encoder_scale, "");
  line("steering_offset", r.steering_offset, "rad");
  line("gyro_bias", r.gyro_bias, "rad/s");
  if (r.steering_offset_gps.samples > 0) {
    line("steering (GPS)", r.steering_offset_gps, "rad");
  }
  std::printf("  whole run: encoder / GPS track length = %.5f over %.1f m\n", r.scale_whole_run,
              r.gps_track_length);
  std::ofstream out(out_path);
  out << orchard_drivers::formatCalibration(r, bag_path);
  out.close();
  if (!out) {
    std::cerr << "calibrate_odometry: cannot write " << out_path << "\n";
    return 1;
  }
  std::printf("written %s\n", out_path.c_str());
  return 0;
}
