#include <gtest/gtest.h>

#include "orchard_map/geodesy.hpp"

using orchard_map::GeoPoint;
using orchard_map::UtmDatum;

// Published coordinates: GeoConvert(1) man page, "33.3 44.4" == "38n 444140.54 3684706.36"
// (given to the centimetre), and AGI STK's Convert MapGridPoint example,
// "LatLon 33.5 74.75" -> "43S 476779 3706747" (given to the metre).
TEST(Geodesy, ForwardMatchesPublishedCoordinates) {
  const UtmDatum d38(38, true, 444000.0, 3684000.0);
  const auto xy = d38.wgs84ToMap({33.3, 44.4});
  EXPECT_NEAR(xy.x() + 444000.0, 444140.54, 0.01);
  EXPECT_NEAR(xy.y() + 3684000.0, 3684706.36, 0.01);

  const UtmDatum d43(43, true, 0.0, 0.0);
  const auto en = d43.wgs84ToMap({33.5, 74.75});
  EXPECT_NEAR(en.x(), 476779.0, 1.0);
  EXPECT_NEAR(en.y(), 3706747.0, 1.0);
}

TEST(Geodesy, ReverseMatchesPublishedCoordinates) {
  const UtmDatum d38(38, true, 444140.54, 3684706.36);
  const GeoPoint g = d38.mapToWgs84({0.0, 0.0});
  // 1 cm on the ground is about 1e-7 deg.
  EXPECT_NEAR(g.latitude, 33.3, 2e-7);
  EXPECT_NEAR(g.longitude, 44.4, 2e-7);
}

TEST(Geodesy, RoundTripIsMillimetreExact) {
  const UtmDatum d(32, true, 706300.0, 6172500.0);
  for (const Eigen::Vector2d p :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(85.0, 104.0), Eigen::Vector2d(-500.0, 2500.0)}) {
    const auto back = d.wgs84ToMap(d.mapToWgs84(p));
    EXPECT_NEAR((back - p).norm(), 0.0, 1e-6) << p.transpose();
  }
}

TEST(Geodesy, StaysInTheDatumZoneAcrossTheBorder) {
  // 12.2 deg E belongs to zone 33, but a map in zone 32 must keep a continuous grid.
  const UtmDatum d(32, true, 0.0, 0.0);
  const auto a = d.wgs84ToMap({55.67, 11.99});
  const auto b = d.wgs84ToMap({55.67, 12.01});
  EXPECT_NEAR((b - a).norm(), 1255.0, 10.0);  // 0.02 deg of longitude at 55.67 N
}

TEST(Geodesy, ConvergenceSignEastOfCentralMeridian) {
  // East of the central meridian grid north points east of true north (gamma > 0).
  const UtmDatum d(32, true, 706300.0, 6172500.0);
  const double gamma = d.convergenceDeg({0.0, 0.0});
  EXPECT_GT(gamma, 2.0);  // about (lon - 9 deg) * sin(lat) = 3.3 * 0.826
  EXPECT_LT(gamma, 3.2);
}

TEST(Geodesy, RejectsBadZone) { EXPECT_THROW(UtmDatum(61, true, 0, 0), std::invalid_argument); }
