// The map datum: map frame = UTM grid shifted to the datum (INTERFACES.md "Frames").
// All projection maths is GeographicLib's (UTMUPS); nothing is hand-written here.
#pragma once

#include <Eigen/Core>

namespace orchard_map {

struct GeoPoint {
  double latitude = 0.0;   ///< deg, WGS84
  double longitude = 0.0;  ///< deg
};

class UtmDatum {
 public:
  UtmDatum() = default;
  /// zone 1..60, north = hemisphere N, easting/northing of the map origin (m).
  UtmDatum(int zone, bool north, double easting, double northing);

  int zone() const { return zone_; }
  bool north() const { return north_; }
  double easting() const { return easting_; }
  double northing() const { return northing_; }

  /// map (x, y) -> UTM (easting, northing) in the datum's zone.
  Eigen::Vector2d mapToUtm(const Eigen::Vector2d& xy) const;
  /// UTM (easting, northing) in the datum's zone -> map (x, y).
  Eigen::Vector2d utmToMap(const Eigen::Vector2d& en) const;
  /// map (x, y) -> WGS84.
  GeoPoint mapToWgs84(const Eigen::Vector2d& xy) const;
  /// WGS84 -> map (x, y), projected in the datum's zone even across a zone border.
  Eigen::Vector2d wgs84ToMap(const GeoPoint& g) const;
  /// Meridian convergence at a map point (deg): grid north minus true north, so a
  /// true-north heading (compass, HDT) becomes a grid heading by subtracting it.
  double convergenceDeg(const Eigen::Vector2d& xy) const;

 private:
  int zone_ = 32;
  bool north_ = true;
  double easting_ = 500000.0;
  double northing_ = 0.0;
};

}  // namespace orchard_map
