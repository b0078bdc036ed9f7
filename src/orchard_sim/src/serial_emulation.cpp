#include "orchard_sim/serial_emulation.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <stdexcept>

#include "orchard_drivers/nmea.hpp"

namespace orchard_sim {

namespace nmea = orchard_drivers::nmea;
using orchard_drivers::IoStatus;

std::string nmeaSentences(const GpsFixData& fix, const TractorState& truth,
                          const orchard_map::UtmDatum& datum, double geoid_separation,
                          double utc_epoch) {
  const double utc = utc_epoch + fix.stamp;
  const auto secs = static_cast<std::time_t>(std::floor(utc));
  std::tm tm{};
  gmtime_r(&secs, &tm);
  const double tod = tm.tm_hour * 3600.0 + tm.tm_min * 60.0 + tm.tm_sec + (utc - std::floor(utc));
  const bool has_fix = fix.quality != 0;
  const auto ll = datum.mapToWgs84(fix.position);
  // Course over ground is a true-north azimuth: grid azimuth plus the meridian convergence.
  const double grid_azimuth = 90.0 - truth.yaw * 180.0 / M_PI;
  double course = std::fmod(grid_azimuth + datum.convergenceDeg(fix.position), 360.0);
  if (course < 0.0) course += 360.0;
  const double speed = std::abs(truth.speed);

  nmea::Gga gga;
  gga.talker = "GN";
  gga.utc_time_s = tod;
  gga.latitude_deg = has_fix ? ll.latitude : nmea::kNaN;
  gga.longitude_deg = has_fix ? ll.longitude : nmea::kNaN;
  gga.quality = static_cast<std::uint8_t>(fix.quality);
  gga.satellites = fix.satellites;
  gga.hdop = fix.hdop;
  gga.altitude_msl_m = has_fix ? fix.altitude - geoid_separation : nmea::kNaN;
  gga.geoid_separation_m = geoid_separation;
  if (fix.quality == 2 || fix.quality == 4 || fix.quality == 5) {
    gga.dgps_age_s = 1.0;
    gga.dgps_station = 1;
  }
  nmea::Rmc rmc;
  rmc.talker = "GN";
  rmc.utc_time_s = tod;
  rmc.valid = has_fix;
  rmc.latitude_deg = gga.latitude_deg;
  rmc.longitude_deg = gga.longitude_deg;
  rmc.speed_mps = speed;
  rmc.course_deg = course;
  rmc.day = tm.tm_mday;
  rmc.month = tm.tm_mon + 1;
  rmc.year = tm.tm_year + 1900;
  rmc.mode = fix.quality == 4 ? 'R' : fix.quality == 5 ? 'F' : fix.quality == 2 ? 'D' : 'A';
  if (!has_fix) rmc.mode = 'N';
  nmea::Gst gst;
  gst.talker = "GN";
  gst.utc_time_s = tod;
  gst.rms = has_fix ? std::hypot(fix.sigma_east, fix.sigma_north) : nmea::kNaN;
  gst.sigma_major_m = std::max(fix.sigma_east, fix.sigma_north);
  gst.sigma_minor_m = std::min(fix.sigma_east, fix.sigma_north);
  gst.orientation_deg = 0.0;
  gst.sigma_lat_m = fix.sigma_north;
  gst.sigma_lon_m = fix.sigma_east;
  gst.sigma_alt_m = fix.sigma_up;
  nmea::Vtg vtg;
  vtg.talker = "GN";
  vtg.course_true_deg = course;
  vtg.speed_knots = speed / nmea::kKnotToMps;
  vtg.speed_kmh = speed * 3.6;
  vtg.mode = rmc.mode == 'N' ? 'N' : 'A';
  std::string out = nmea::writeGga(gga) + nmea::writeRmc(rmc);
  if (has_fix) out += nmea::writeGst(gst);
  return out + nmea::writeVtg(vtg);
}

SerialEmulation::SerialEmulation(const std::string& lms200_link, const std::string& gnss_link,
                                 const orchard_drivers::lms200::Lms200Emulator::Options& lms200)
    : scanner_(lms200) {
  auto open = [](const std::string& link) {
    auto pty = std::make_unique<orchard_drivers::PseudoTerminal>();
    if (!pty->open(link)) {
      throw std::runtime_error("cannot create the pseudo-terminal " + link + ": " + pty->error());
    }
    return pty;
  };
  if (!lms200_link.empty()) lms_pty_ = open(lms200_link);
  if (!gnss_link.empty()) gnss_pty_ = open(gnss_link);
}

void SerialEmulation::poll() {
  if (!lms_pty_) return;
  std::vector<std::uint8_t> in;
  while (lms_pty_->read(in, 0) == IoStatus::kOk) {
  }
  if (in.empty()) return;
  // Bytes sent at another rate than the scanner's arrive as noise: it cannot answer them.
  const int line = lms_pty_->lineBaud();
  if (line != 0 && static_cast<unsigned>(line) != scanner_.baud()) return;
  const auto reply = scanner_.onHostBytes(in);
  if (!reply.empty() && lms_pty_->write(reply, 50) != IoStatus::kOk) ++write_errors_;
}

void SerialEmulation::onScan(const LaserScanData& scan) {
  if (!lms_pty_) return;
  poll();
  auto telegram = scanner_.scanTelegram(scan.ranges);
  if (!telegram) return;
  // The mirror turns at 75 Hz; a 0.5 deg scan interlaces a second turn (as the driver's
  // age model); 8N1 needs 10 bits per byte.
  const double turns =
      scanner_.angleDeg() / 360.0 + (scanner_.resolutionCentideg() < 100 ? 1.0 : 0.0);
  const double due = scan.stamp + turns / 75.0 + telegram->size() * 10.0 / scanner_.baud();
  pending_.emplace_back(due, std::move(*telegram));
}

void SerialEmulation::advance(double t) {
  while (!pending_.empty() && pending_.front().first <= t) {
    auto& bytes = pending_.front().second;
    const int line = lms_pty_->lineBaud();
    if (line != 0 && static_cast<unsigned>(line) != scanner_.baud()) {
      for (auto& b : bytes) b = static_cast<std::uint8_t>(b * 151u + 17u);  // read as noise
    }
    if (lms_pty_->write(bytes, 50) == IoStatus::kOk) {
      ++scans_written_;
    } else {
      ++write_errors_;
    }
    pending_.pop_front();
  }
}

void SerialEmulation::onFix(const GpsFixData& fix, const TractorState& truth,
                            const orchard_map::UtmDatum& datum, double geoid_separation,
                            double utc_epoch) {
  if (!gnss_pty_) return;
  const std::string s = nmeaSentences(fix, truth, datum, geoid_separation, utc_epoch);
  if (gnss_pty_->write(s, 50) == IoStatus::kOk) {
    ++fixes_written_;
  } else {
    ++write_errors_;
  }
}

}  // namespace orchard_sim
