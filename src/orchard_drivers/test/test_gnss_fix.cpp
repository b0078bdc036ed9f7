#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "orchard_drivers/gnss_fix.hpp"

using namespace orchard_drivers;
using namespace orchard_drivers::gnss;

namespace {
std::optional<Fix> feed(FixAssembler& a, const std::string& line) {
  const auto r = nmea::parseLine(line);
  EXPECT_TRUE(r.sentence.has_value()) << line << ": " << r.error;
  return r.sentence ? a.onSentence(*r.sentence) : std::nullopt;
}

std::vector<Fix> fixesOf(const std::string& log) {
  std::ifstream in(std::string(ORCHARD_SHARED_DATA) + "/nmea/" + log);
  EXPECT_TRUE(in.good()) << "missing real log " << ORCHARD_SHARED_DATA << "/nmea/" << log;
  FixAssembler a;
  nmea::LineSplitter split;
  std::vector<Fix> out;
  std::string chunk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& line : split.feed(chunk + "\r\n")) {
    const auto r = nmea::parseLine(line);
    if (r.sentence) {
      if (auto f = a.onSentence(*r.sentence)) out.push_back(*f);
    }
  }
  return out;
}
}  // namespace

TEST(GnssFix, QualitiesAreKeptApart) {
  EXPECT_EQ(navStatus(4), NavStatus::kGbasFix);
  EXPECT_EQ(navStatus(5), NavStatus::kGbasFix);
  EXPECT_EQ(navStatus(2), NavStatus::kSbasFix);
  EXPECT_EQ(navStatus(1), NavStatus::kFix);
  EXPECT_EQ(navStatus(0), NavStatus::kNoFix);
  EXPECT_EQ(navStatus(6), NavStatus::kNoFix);  // dead reckoning is not a measurement
  // The fix itself carries the GGA quality, so RTK fixed and float stay distinguishable.
  FixAssembler a;
  const auto fixed = feed(a, nmea::writeGga([] {
                            nmea::Gga g;
                            g.utc_time_s = 100.0;
                            g.latitude_deg = 55.67;
                            g.longitude_deg = 12.3;
                            g.quality = 4;
                            g.satellites = 14;
                            g.hdop = 0.5;
                            g.altitude_msl_m = 30.0;
                            g.geoid_separation_m = 39.0;
                            return g;
                          }()));
  ASSERT_TRUE(fixed);
  EXPECT_EQ(fixed->quality, 4);
  EXPECT_NEAR(fixed->altitude_m, 69.0, 1e-6);  // ellipsoidal = MSL + separation
  EXPECT_FALSE(fixed->covariance_from_gst);
  // No GST: sigma = 0.01 m per HDOP for RTK fixed -> 5 mm at HDOP 0.5.
  EXPECT_NEAR(std::sqrt(fixed->covariance[0]), 0.005, 1e-9);
  EXPECT_NEAR(std::sqrt(fixed->covariance[8]), 0.010, 1e-9);
}

TEST(GnssFix, CovarianceFromTheGstOfTheEpoch) {
  FixAssembler a;
  nmea::Gst gst;
  gst.utc_time_s = 99.9;
  gst.sigma_lat_m = 0.03;
  gst.sigma_lon_m = 0.02;
  gst.sigma_alt_m = 0.05;
  EXPECT_FALSE(feed(a, nmea::writeGst(gst)));
  nmea::Gga g;
  g.utc_time_s = 100.0;
  g.latitude_deg = 55.67;
  g.longitude_deg = 12.3;
  g.quality = 5;
  g.satellites = 9;
  g.hdop = 1.2;
  const auto f = feed(a, nmea::writeGga(g));
  ASSERT_TRUE(f);
  EXPECT_TRUE(f->covariance_from_gst);
  EXPECT_NEAR(f->covariance[0], 0.02 * 0.02, 1e-9);  // east = longitude sigma
  EXPECT_NEAR(f->covariance[4], 0.03 * 0.03, 1e-9);  // north = latitude sigma
  EXPECT_NEAR(f->covariance[8], 0.05 * 0.05, 1e-9);
  // A GST older than the limit is not used.
  g.utc_time_s = 110.0;
  const auto later = feed(a, nmea::writeGga(g));
  ASSERT_TRUE(later);
  EXPECT_FALSE(later->covariance_from_gst);
  EXPECT_NEAR(std::sqrt(later->covariance[0]), 0.15 * 1.2, 1e-9);
}

TEST(GnssFix, UtcDeltaAcrossMidnight) {
  EXPECT_NEAR(utcDelta(86399.5, 0.5), 1.0, 1e-9);
  EXPECT_NEAR(utcDelta(0.5, 86399.5), -1.0, 1e-9);
}

TEST(GnssFix, RealRtkLogGivesRtkFixedFixes) {
  const auto fixes = fixesOf("rtk-fixed-gnrmc-gngga.log");
  ASSERT_EQ(fixes.size(), 120u);  // 120 GGA in the log
  for (const auto& f : fixes) {
    EXPECT_EQ(f.quality, 4);
    EXPECT_EQ(f.status, NavStatus::kGbasFix);
    EXPECT_EQ(f.satellites, 12);
    EXPECT_GE(f.hdop, 0.47);
    EXPECT_LE(f.hdop, 0.51);
  }
}

TEST(GnssFix, RealPolarx2LogCarriesGstSigmas) {
  const auto fixes = fixesOf("gpsd-polarx2.log");
  ASSERT_EQ(fixes.size(), 5u);
  int with_gst = 0;
  for (const auto& f : fixes) with_gst += f.covariance_from_gst ? 1 : 0;
  EXPECT_GE(with_gst, 4);  // the first GGA may come before the first GST
}

TEST(GnssFix, RealDgpsAndSingleLogs) {
  for (const auto& f : fixesOf("gpsd-skytraq-dgps.log")) {
    EXPECT_EQ(f.quality, 2);
    EXPECT_EQ(f.status, NavStatus::kSbasFix);
  }
  const auto ublox = fixesOf("gpsd-ublox-zed-f9p-nmea.log");
  ASSERT_EQ(ublox.size(), 29u);
  for (const auto& f : ublox) EXPECT_EQ(f.quality, 1);
}
