// From NMEA sentences to what the GNSS nodelet publishes, ROS-free: one fix per GGA with the
// receiver's quality kept as received (RTK fixed 4 and RTK float 5 apart, unlike
// nmea_navsat_driver), a covariance from the GST of the same epoch when the receiver sends
// one, else from the fix quality and HDOP; velocity from VTG/RMC and heading from HDT.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "orchard_drivers/nmea.hpp"

namespace orchard_drivers {
namespace gnss {

/// sensor_msgs/NavSatStatus values.
enum class NavStatus : std::int8_t { kNoFix = -1, kFix = 0, kSbasFix = 1, kGbasFix = 2 };
/// GGA quality -> NavSatStatus: 1, 3 -> FIX; 2, 9 -> SBAS; 4, 5 -> GBAS (RTK); 0, 6 (dead
/// reckoning), 7 (manual), 8 (simulation) and anything else -> NO_FIX (not a measurement).
NavStatus navStatus(std::uint8_t quality);

/// 1-sigma horizontal error per unit HDOP when no GST is available (m): RTK fixed 0.01,
/// RTK float 0.15, DGPS 0.5, single (1, 3) 2.0, others 10. Vertical = 2 x horizontal.
/// (Typical receiver specifications: RTK 1 cm + 1 ppm, float decimetres, SBAS/DGPS about
/// half a metre, autonomous a few metres, at HDOP ~1.)
double sigmaPerHdop(std::uint8_t quality);

struct Fix {
  double utc_time_s = nmea::kNaN;  ///< of the GGA
  double latitude_deg = nmea::kNaN, longitude_deg = nmea::kNaN;
  double altitude_m = nmea::kNaN;  ///< above the WGS84 ellipsoid (GGA altitude + separation)
  std::uint8_t quality = 0;
  NavStatus status = NavStatus::kNoFix;
  int satellites = 0;
  double hdop = nmea::kNaN;
  /// ENU covariance (east, north, up), row-major 3x3 as NavSatFix wants it.
  std::array<double, 9> covariance{};
  bool covariance_from_gst = false;  ///< else approximated from quality and HDOP
  double sigma_lat_m = nmea::kNaN, sigma_lon_m = nmea::kNaN, sigma_alt_m = nmea::kNaN;  ///< GST
};

struct Velocity {
  double speed_mps = nmea::kNaN;
  double course_true_deg = nmea::kNaN;  ///< over ground, from true north clockwise
};

class FixAssembler {
 public:
  /// A GST is used for the GGA of the same epoch (UTC within 0.05 s), or for the next GGA
  /// when it comes first within `gst_max_age_s` (receivers send GST after GGA; a GST of the
  /// previous epoch still describes the current one).
  explicit FixAssembler(double gst_max_age_s = 1.5) : gst_max_age_s_(gst_max_age_s) {}

  /// Feeds a parsed sentence; returns a fix for each GGA.
  std::optional<Fix> onSentence(const nmea::Sentence& s);
  /// The latest velocity (VTG preferred, else RMC) and true heading (HDT), if any.
  std::optional<Velocity> velocity() const { return velocity_; }
  std::optional<double> headingTrueDeg() const { return heading_; }

 private:
  double gst_max_age_s_;
  std::optional<nmea::Gst> gst_;
  std::optional<Velocity> velocity_;
  std::optional<double> heading_;
};

/// Seconds from a to b on a 24 h UTC clock (handles midnight), in (-43200, 43200].
double utcDelta(double a, double b);

}  // namespace gnss
}  // namespace orchard_drivers
