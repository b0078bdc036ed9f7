#include "orchard_map/geodesy.hpp"

#include <GeographicLib/UTMUPS.hpp>

#include <stdexcept>
#include <string>

namespace orchard_map {

UtmDatum::UtmDatum(int zone, bool north, double easting, double northing)
    : zone_(zone), north_(north), easting_(easting), northing_(northing) {
  if (zone < GeographicLib::UTMUPS::MINUTMZONE || zone > GeographicLib::UTMUPS::MAXUTMZONE) {
    throw std::invalid_argument("UTM zone " + std::to_string(zone) + " is not in 1..60");
  }
}

Eigen::Vector2d UtmDatum::mapToUtm(const Eigen::Vector2d& xy) const {
  return {xy.x() + easting_, xy.y() + northing_};
}

Eigen::Vector2d UtmDatum::utmToMap(const Eigen::Vector2d& en) const {
  return {en.x() - easting_, en.y() - northing_};
}

GeoPoint UtmDatum::mapToWgs84(const Eigen::Vector2d& xy) const {
  const Eigen::Vector2d en = mapToUtm(xy);
  GeoPoint g;
  GeographicLib::UTMUPS::Reverse(zone_, north_, en.x(), en.y(), g.latitude, g.longitude);
  return g;
}

Eigen::Vector2d UtmDatum::wgs84ToMap(const GeoPoint& g) const {
  int zone = 0;
  bool north = true;
  double e = 0.0, n = 0.0;
  // setzone = the datum's zone: a map never changes zone at a zone border.
  GeographicLib::UTMUPS::Forward(g.latitude, g.longitude, zone, north, e, n, zone_);
  if (north != north_) {
    // Same zone, other hemisphere: shift by the false northing so the grid stays continuous.
    n += north_ ? -GeographicLib::UTMUPS::UTMShift() : GeographicLib::UTMUPS::UTMShift();
  }
  return utmToMap({e, n});
}

double UtmDatum::convergenceDeg(const Eigen::Vector2d& xy) const {
  const Eigen::Vector2d en = mapToUtm(xy);
  double lat = 0.0, lon = 0.0, gamma = 0.0, k = 0.0;
  GeographicLib::UTMUPS::Reverse(zone_, north_, en.x(), en.y(), lat, lon, gamma, k);
  return gamma;
}

}  // namespace orchard_map
