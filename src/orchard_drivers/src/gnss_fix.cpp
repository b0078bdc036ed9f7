#include "orchard_drivers/gnss_fix.hpp"

#include <cmath>

namespace orchard_drivers {
namespace gnss {

NavStatus navStatus(std::uint8_t quality) {
  switch (quality) {
    case 1:
    case 3:
      return NavStatus::kFix;
    case 2:
    case 9:
      return NavStatus::kSbasFix;
    case 4:
    case 5:
      return NavStatus::kGbasFix;
    default:
      return NavStatus::kNoFix;
  }
}

double sigmaPerHdop(std::uint8_t quality) {
  switch (quality) {
    case 4:
      return 0.01;
    case 5:
      return 0.15;
    case 2:
    case 9:
      return 0.5;
    case 1:
    case 3:
      return 2.0;
    default:
      return 10.0;
  }
}

double utcDelta(double a, double b) {
  double d = std::fmod(b - a, 86400.0);
  if (d > 43200.0) d -= 86400.0;
  if (d <= -43200.0) d += 86400.0;
  return d;
}

namespace {
void setCovariance(Fix& f, double se, double sn, double su) {
  f.covariance = {se * se, 0.0, 0.0, 0.0, sn * sn, 0.0, 0.0, 0.0, su * su};
}
bool usable(double sigma) { return std::isfinite(sigma) && sigma > 0.0; }
}  // namespace

std::optional<Fix> FixAssembler::onSentence(const nmea::Sentence& s) {
  if (const auto* gga = std::get_if<nmea::Gga>(&s)) {
    Fix f;
    f.utc_time_s = gga->utc_time_s;
    f.latitude_deg = gga->latitude_deg;
    f.longitude_deg = gga->longitude_deg;
    f.altitude_m = gga->ellipsoidalAltitude();
    f.quality = gga->quality;
    f.status = gga->hasPosition() ? navStatus(gga->quality) : NavStatus::kNoFix;
    f.satellites = gga->satellites;
    f.hdop = gga->hdop;
    const double h = std::isfinite(gga->hdop) && gga->hdop > 0.0 ? gga->hdop : 99.0;
    const double sh = sigmaPerHdop(gga->quality) * h;
    setCovariance(f, sh, sh, 2.0 * sh);
    if (gst_ && std::isfinite(gga->utc_time_s) && std::isfinite(gst_->utc_time_s)) {
      const double age = utcDelta(gst_->utc_time_s, gga->utc_time_s);
      if (age >= -0.05 && age <= gst_max_age_s_ && usable(gst_->sigma_lat_m) &&
          usable(gst_->sigma_lon_m)) {
        f.sigma_lat_m = gst_->sigma_lat_m;
        f.sigma_lon_m = gst_->sigma_lon_m;
        f.sigma_alt_m = gst_->sigma_alt_m;
        const double su = usable(gst_->sigma_alt_m) ? gst_->sigma_alt_m : 2.0 * sh;
        setCovariance(f, gst_->sigma_lon_m, gst_->sigma_lat_m, su);
        f.covariance_from_gst = true;
      }
    }
    return f;
  }
  if (const auto* gst = std::get_if<nmea::Gst>(&s)) {
    gst_ = *gst;
    return std::nullopt;
  }
  if (const auto* vtg = std::get_if<nmea::Vtg>(&s)) {
    Velocity v;
    v.speed_mps = vtg->speedMps();
    v.course_true_deg = vtg->course_true_deg;
    if (std::isfinite(v.speed_mps)) velocity_ = v;
    return std::nullopt;
  }
  if (const auto* rmc = std::get_if<nmea::Rmc>(&s)) {
    if (rmc->valid && std::isfinite(rmc->speed_mps)) {
      velocity_ = Velocity{rmc->speed_mps, rmc->course_deg};
    }
    return std::nullopt;
  }
  if (const auto* hdt = std::get_if<nmea::Hdt>(&s)) {
    if (std::isfinite(hdt->heading_true_deg)) heading_ = hdt->heading_true_deg;
  }
  return std::nullopt;
}

}  // namespace gnss
}  // namespace orchard_drivers
