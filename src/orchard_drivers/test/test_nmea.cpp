// NMEA 0183: hand-checked sentences, checksum rejection, empty fields, the streaming line
// splitter, writer -> parser round trips, and four real receiver logs (read in place from
// the shared data directory, ORCHARD_SHARED_DATA).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "orchard_drivers/nmea.hpp"

using namespace orchard_drivers::nmea;

namespace {

template <class T>
T parseAs(const std::string& line) {
  const ParseResult r = parseLine(line);
  EXPECT_EQ(r.status, LineStatus::kSentence) << line << ": " << r.error;
  if (!r.sentence || !std::holds_alternative<T>(*r.sentence)) return T{};
  return std::get<T>(*r.sentence);
}

/// Body with a fresh checksum (to build test sentences with deliberately odd fields).
std::string withChecksum(const std::string& body) {
  std::string s = sentence(body);
  return s.substr(0, s.size() - 2);  // without CRLF
}

struct LogResult {
  ParserStats parser;
  SplitterStats splitter;
  std::vector<Gga> gga;
  std::vector<Rmc> rmc;
  std::vector<Gst> gst;
  std::vector<Vtg> vtg;
};

/// Reads a shared log, feeds it to the splitter in random chunks (fixed seed) and parses every
/// line. Fails the test (not silently passes) when the shared data directory is missing.
LogResult readLog(const std::string& name) {
  LogResult out;
  const std::string dir = ORCHARD_SHARED_DATA;
  if (!std::filesystem::is_directory(dir)) {
    ADD_FAILURE() << "shared data directory " << dir
                  << " is missing: the NMEA tests need the real receiver logs described in "
                     "shared/data/README.md";
    return out;
  }
  const std::string path = dir + "/nmea/" + name;
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    ADD_FAILURE() << "cannot read " << path;
    return out;
  }
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string bytes = ss.str();
  LineSplitter splitter;
  Parser parser;
  std::mt19937 rng(42);
  std::uniform_int_distribution<std::size_t> chunk(1, 64);
  for (std::size_t pos = 0; pos < bytes.size();) {
    const std::size_t n = std::min(chunk(rng), bytes.size() - pos);
    for (const std::string& line : splitter.feed(bytes.data() + pos, n)) {
      const ParseResult r = parser.parse(line);
      EXPECT_NE(r.status, LineStatus::kMalformed) << name << ": " << line << ": " << r.error;
      if (!r.sentence) continue;
      if (auto* g = std::get_if<Gga>(&*r.sentence)) out.gga.push_back(*g);
      if (auto* m = std::get_if<Rmc>(&*r.sentence)) out.rmc.push_back(*m);
      if (auto* g = std::get_if<Gst>(&*r.sentence)) out.gst.push_back(*g);
      if (auto* v = std::get_if<Vtg>(&*r.sentence)) out.vtg.push_back(*v);
    }
    pos += n;
  }
  out.parser = parser.stats();
  out.splitter = splitter.stats();
  return out;
}

// Metres per degree of latitude (WGS84, mean); used only for centimetre-level comparisons.
constexpr double kMetresPerDegree = 111320.0;

}  // namespace

// ---------------------------------------------------------------- single sentences

TEST(Nmea, HandCheckedGga) {
  // First GGA of the RTK log. 4846.4008666 N = 48 deg + 46.4008666 min; 00854.7249096 E =
  // 8 deg + 54.7249096 min.
  const Gga g = parseAs<Gga>(
      "$GNGGA,092542.00,4846.4008666,N,00854.7249096,E,4,12,0.47,419.166,M,47.535,M,0.0,0000*66");
  EXPECT_EQ(g.talker, "GN");
  EXPECT_DOUBLE_EQ(g.utc_time_s, 9 * 3600 + 25 * 60 + 42.0);
  EXPECT_NEAR(g.latitude_deg, 48.0 + 46.4008666 / 60.0, 1e-12);
  EXPECT_NEAR(g.longitude_deg, 8.0 + 54.7249096 / 60.0, 1e-12);
  EXPECT_NEAR(g.latitude_deg, 48.773347777, 1e-9);  // by hand: 46.4008666 / 60 = 0.7733477767
  EXPECT_EQ(g.quality, 4);
  EXPECT_EQ(g.satellites, 12);
  EXPECT_DOUBLE_EQ(g.hdop, 0.47);
  EXPECT_DOUBLE_EQ(g.altitude_msl_m, 419.166);
  EXPECT_DOUBLE_EQ(g.geoid_separation_m, 47.535);
  EXPECT_NEAR(g.ellipsoidalAltitude(), 466.701, 1e-9);  // NavSatFix altitude (INTERFACES.md)
  EXPECT_DOUBLE_EQ(g.dgps_age_s, 0.0);
  EXPECT_EQ(g.dgps_station, 0);
  EXPECT_TRUE(g.hasPosition());
}

TEST(Nmea, SouthWestHemispheresAreNegative) {
  const Gga s =
      parseAs<Gga>("$GNGGA,003956.00,4552.65403,S,17030.00668,E,1,12,0.64,14.2,M,1.8,M,,*56");
  EXPECT_NEAR(s.latitude_deg, -(45.0 + 52.65403 / 60.0), 1e-12);
  EXPECT_NEAR(s.longitude_deg, 170.0 + 30.00668 / 60.0, 1e-12);
  EXPECT_TRUE(std::isnan(s.dgps_age_s));
  EXPECT_EQ(s.dgps_station, -1);
  const Gga w = parseAs<Gga>("$GPGGA,112257.00,3844.24011,N,00908.43828,W,1,03,10.5,,,,,,*72");
  EXPECT_NEAR(w.longitude_deg, -(9.0 + 8.43828 / 60.0), 1e-12);
  EXPECT_TRUE(std::isnan(w.altitude_msl_m));  // PolaRx2 sends no altitude
  EXPECT_TRUE(std::isnan(w.ellipsoidalAltitude()));
}

TEST(Nmea, EmptyFieldsBeforeAFix) {
  const Gga g = parseAs<Gga>(withChecksum("GPGGA,,,,,,0,00,99.99,,,,,,"));
  EXPECT_EQ(g.quality, 0);
  EXPECT_TRUE(std::isnan(g.latitude_deg));
  EXPECT_TRUE(std::isnan(g.utc_time_s));
  EXPECT_FALSE(g.hasPosition());
  const Rmc r = parseAs<Rmc>(withChecksum("GPRMC,,V,,,,,,,,,,N"));
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.year, 0);
  EXPECT_TRUE(std::isnan(r.speed_mps));
  EXPECT_EQ(r.mode, 'N');
  const Gst s = parseAs<Gst>(withChecksum("GPGST,,,,,,,,"));
  EXPECT_TRUE(std::isnan(s.sigma_lat_m));
  const Vtg v = parseAs<Vtg>(withChecksum("GPVTG,,T,,M,,N,,K,N"));
  EXPECT_TRUE(std::isnan(v.speedMps()));
  const Hdt h = parseAs<Hdt>(withChecksum("GPHDT,,T"));
  EXPECT_TRUE(std::isnan(h.heading_true_deg));
  // Truncated sentence (trailing fields missing altogether): still no crash.
  const Gga t = parseAs<Gga>(withChecksum("GPGGA,120000.00,4800.0,N,00800.0,E,1"));
  EXPECT_EQ(t.quality, 1);
  EXPECT_TRUE(std::isnan(t.hdop));
}

TEST(Nmea, RmcVtgHdtGst) {
  const Rmc r =
      parseAs<Rmc>("$GPRMC,112257.00,A,3844.24011,N,00908.43828,W,0.1,339.1,220312,5.6,E,A*26");
  EXPECT_TRUE(r.valid);
  EXPECT_EQ(r.day, 22);
  EXPECT_EQ(r.month, 3);
  EXPECT_EQ(r.year, 2012);
  EXPECT_NEAR(r.speed_mps, 0.1 * 1852.0 / 3600.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.course_deg, 339.1);
  EXPECT_DOUBLE_EQ(r.magnetic_variation_deg, 5.6);
  EXPECT_EQ(r.mode, 'A');
  const Vtg v = parseAs<Vtg>("$GPVTG,339.1,T,333.5,M,0.1,N,0.1,K,A*2D");
  EXPECT_DOUBLE_EQ(v.course_true_deg, 339.1);
  EXPECT_DOUBLE_EQ(v.course_magnetic_deg, 333.5);
  EXPECT_NEAR(v.speedMps(), 0.1 / 3.6, 1e-12);
  const Gst g =
      parseAs<Gst>("$GPGST,112257.00,0.387,317.719,3.872,1.791,317.563,10.659,180.746*61");
  EXPECT_DOUBLE_EQ(g.sigma_lat_m, 317.563);
  EXPECT_DOUBLE_EQ(g.sigma_lon_m, 10.659);
  EXPECT_DOUBLE_EQ(g.sigma_alt_m, 180.746);
  const Hdt h = parseAs<Hdt>(withChecksum("GNHDT,274.07,T"));
  EXPECT_EQ(h.talker, "GN");
  EXPECT_DOUBLE_EQ(h.heading_true_deg, 274.07);
  // Legacy VTG without unit letters (NMEA before 2.0).
  const Vtg old = parseAs<Vtg>(withChecksum("GPVTG,054.7,034.4,005.5,010.2"));
  EXPECT_DOUBLE_EQ(old.speed_kmh, 10.2);
}

TEST(Nmea, ChecksumsAreRequiredAndChecked) {
  const std::string good =
      "$GNGGA,092542.00,4846.4008666,N,00854.7249096,E,4,12,0.47,419.166,M,47.535,M,0.0,0000*66";
  EXPECT_EQ(checksum(good.substr(1, good.size() - 4)), "66");
  std::string bad = good;
  bad[20] = '9';  // a digit of the latitude changed, checksum kept
  ParseResult r = parseLine(bad);
  EXPECT_EQ(r.status, LineStatus::kBadChecksum);
  EXPECT_NE(r.error.find("'66'"), std::string::npos) << r.error;
  EXPECT_FALSE(r.sentence);
  r = parseLine(good.substr(0, good.size() - 3));  // no "*66"
  EXPECT_EQ(r.status, LineStatus::kNoChecksum);
  r = parseLine(good.substr(0, good.size() - 1));  // "*6"
  EXPECT_EQ(r.status, LineStatus::kBadChecksum);
  std::string lower = "$GPVTG,339.1,T,333.5,M,0.1,N,0.1,K,A*2D";
  lower.back() = 'd';  // lower-case hex digits are accepted
  EXPECT_EQ(parseLine(lower).status, LineStatus::kSentence);

  Parser p;
  p.parse(good);
  p.parse(bad);
  p.parse(good.substr(0, good.size() - 3));
  EXPECT_EQ(p.stats().gga, 1u);
  EXPECT_EQ(p.stats().checksum_errors, 1u);
  EXPECT_EQ(p.stats().checksum_missing, 1u);
}

TEST(Nmea, MalformedFieldsNameFieldAndValue) {
  ParseResult r =
      parseLine(withChecksum("GPGGA,092542.00,48x6.40,N,00854.72,E,1,08,1.0,1.0,M,1.0,M,,"));
  EXPECT_EQ(r.status, LineStatus::kMalformed);
  EXPECT_NE(r.error.find("GGA field latitude: value '48x6.40'"), std::string::npos) << r.error;
  r = parseLine(withChecksum("GPGGA,092542.00,4806.40,Q,00854.72,E,1,08,1.0,1.0,M,1.0,M,,"));
  EXPECT_EQ(r.status, LineStatus::kMalformed);
  EXPECT_NE(r.error.find("N/S"), std::string::npos) << r.error;
  r = parseLine(withChecksum("GPGGA,256000.00,4806.40,N,00854.72,E,1,08,1.0,1.0,M,1.0,M,,"));
  EXPECT_EQ(r.status, LineStatus::kMalformed);  // hour 25
  r = parseLine(withChecksum("GPGGA,092542.00,4866.40,N,00854.72,E,1,08,1.0,1.0,M,1.0,M,,"));
  EXPECT_EQ(r.status, LineStatus::kMalformed);  // 66 minutes
  r = parseLine(withChecksum("GPRMC,092542.00,A,4806.4,N,00854.7,E,0.0,,310420x,,,A"));
  EXPECT_EQ(r.status, LineStatus::kMalformed);
  r = parseLine(withChecksum("GPGGA,092542.00,4806.40,N,00854.72,E,1,08,1e3,1.0,M,1.0,M,,"));
  EXPECT_EQ(r.status, LineStatus::kMalformed);  // exponent form is not NMEA
  EXPECT_EQ(parseLine(withChecksum("GPGSV,1,1,00")).status, LineStatus::kUnsupported);
  EXPECT_EQ(parseLine(withChecksum("PSTI,030,1")).status, LineStatus::kUnsupported);
  EXPECT_EQ(parseLine("# comment").status, LineStatus::kComment);
  EXPECT_EQ(parseLine("hello").status, LineStatus::kNotNmea);
}

// ---------------------------------------------------------------- line splitter

TEST(NmeaSplitter, LineEndingsGarbageAndOverlongLines) {
  LineSplitter s;
  auto lines = s.feed(std::string_view("$A\r\n$B\n$C\r$D\n\r$E\n\n"));
  EXPECT_EQ(lines, (std::vector<std::string>{"$A", "$B", "$C", "$D", "$E"}));
  // Noise before a sentence, and a sentence whose end was lost: '$' starts a new line.
  lines = s.feed(std::string_view("xyz$GPHDT,1.0,T*00$GPHDT,2.0,T*11\r\n"));
  EXPECT_EQ(lines, (std::vector<std::string>{"$GPHDT,2.0,T*11"}));
  EXPECT_EQ(s.stats().garbage_bytes, 3u + 15u);
  // Control characters damage the line.
  lines =
      s.feed(std::string("$GPH\x01"
                         "DT,1.0,T*00\r\n$OK\r\n",
                         23));
  EXPECT_EQ(lines, (std::vector<std::string>{"$OK"}));
  // 256 characters pass, 257 are dropped and counted.
  const std::string ok = "$" + std::string(kMaxLineLength - 1, 'A');
  const std::string too_long = "$" + std::string(kMaxLineLength, 'A');
  lines = s.feed(ok + "\r\n" + too_long + "\r\n$NEXT\r\n");
  EXPECT_EQ(lines, (std::vector<std::string>{ok, "$NEXT"}));
  EXPECT_EQ(s.stats().overlong_lines, 1u);
  // '#' comment lines are kept whole even if they contain '$'.
  lines = s.feed(std::string_view("# price $5\n"));
  EXPECT_EQ(lines, (std::vector<std::string>{"# price $5"}));
}

TEST(NmeaSplitter, ChunkingDoesNotMatter) {
  std::string stream;
  for (int i = 0; i < 50; ++i) {
    Hdt h;
    h.heading_true_deg = i * 7.0;
    stream += writeHdt(h);
    if (i % 7 == 0) stream += "garbage";
  }
  LineSplitter whole;
  const auto expected = whole.feed(stream);
  ASSERT_EQ(expected.size(), 50u);
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::size_t> chunk(1, 20);
  LineSplitter split;
  std::vector<std::string> got;
  for (std::size_t pos = 0; pos < stream.size();) {
    const std::size_t n = std::min(chunk(rng), stream.size() - pos);
    for (auto& l : split.feed(stream.data() + pos, n)) got.push_back(l);
    pos += n;
  }
  EXPECT_EQ(got, expected);
  EXPECT_EQ(split.stats().garbage_bytes, whole.stats().garbage_bytes);
}

// ---------------------------------------------------------------- writer round trips

TEST(NmeaWriter, RoundTrips) {
  Gga g;
  g.talker = "GN";
  g.utc_time_s = 12 * 3600 + 34 * 60 + 56.78;
  g.latitude_deg = -33.8567844;
  g.longitude_deg = 151.2152967;
  g.quality = 5;
  g.satellites = 9;
  g.hdop = 0.9;
  g.altitude_msl_m = 12.345;
  g.geoid_separation_m = 22.1;
  g.dgps_age_s = 1.5;
  g.dgps_station = 17;
  const std::string line = writeGga(g);
  EXPECT_EQ(line.substr(line.size() - 2), "\r\n");
  const Gga p = parseAs<Gga>(line);
  // 7 decimals of minutes: 1e-7 / 60 deg = 1.7e-9 deg (0.2 mm) resolution, half of it error.
  EXPECT_NEAR(p.latitude_deg, g.latitude_deg, 1e-9);
  EXPECT_NEAR(p.longitude_deg, g.longitude_deg, 1e-9);
  EXPECT_NEAR(p.utc_time_s, g.utc_time_s, 0.005);  // centiseconds
  EXPECT_EQ(p.quality, 5);
  EXPECT_EQ(p.satellites, 9);
  EXPECT_DOUBLE_EQ(p.hdop, 0.9);
  EXPECT_DOUBLE_EQ(p.altitude_msl_m, 12.345);
  EXPECT_DOUBLE_EQ(p.geoid_separation_m, 22.1);
  EXPECT_DOUBLE_EQ(p.dgps_age_s, 1.5);
  EXPECT_EQ(p.dgps_station, 17);

  // Rounding carries: 59.99999999 minutes -> next degree; 59.999 s -> next minute.
  Gga c;
  c.utc_time_s = 3599.999;
  c.latitude_deg = 10.0 + 59.999999999 / 60.0;
  c.longitude_deg = -(179.0 + 59.999999999 / 60.0);
  const Gga pc = parseAs<Gga>(writeGga(c));
  EXPECT_NEAR(pc.latitude_deg, 11.0, 1e-9);
  EXPECT_NEAR(pc.longitude_deg, -180.0, 1e-9);
  EXPECT_DOUBLE_EQ(pc.utc_time_s, 3600.0);
  EXPECT_TRUE(std::isnan(pc.altitude_msl_m));  // NaN written as an empty field

  Rmc r;
  r.utc_time_s = 100.5;
  r.valid = true;
  r.latitude_deg = 55.5;
  r.longitude_deg = 10.25;
  r.speed_mps = 2.0;
  r.course_deg = 123.45;
  r.day = 29, r.month = 2, r.year = 2024;
  r.magnetic_variation_deg = -3.5;
  r.mode = 'R';
  r.nav_status = 'V';
  const Rmc pr = parseAs<Rmc>(writeRmc(r));
  EXPECT_TRUE(pr.valid);
  EXPECT_NEAR(pr.speed_mps, 2.0, 0.0005 * kKnotToMps);  // knots with 3 decimals
  EXPECT_DOUBLE_EQ(pr.course_deg, 123.45);
  EXPECT_EQ(pr.day, 29);
  EXPECT_EQ(pr.month, 2);
  EXPECT_EQ(pr.year, 2024);
  EXPECT_DOUBLE_EQ(pr.magnetic_variation_deg, -3.5);
  EXPECT_EQ(pr.mode, 'R');
  EXPECT_EQ(pr.nav_status, 'V');

  Gst s;
  s.utc_time_s = 1.0;
  s.rms = 0.5;
  s.sigma_lat_m = 0.012;
  s.sigma_lon_m = 0.015;
  s.sigma_alt_m = 0.03;
  const Gst ps = parseAs<Gst>(writeGst(s));
  EXPECT_DOUBLE_EQ(ps.sigma_lat_m, 0.012);
  EXPECT_DOUBLE_EQ(ps.sigma_lon_m, 0.015);
  EXPECT_DOUBLE_EQ(ps.sigma_alt_m, 0.03);
  EXPECT_TRUE(std::isnan(ps.sigma_major_m));

  Vtg v;
  v.course_true_deg = 45.0;
  v.speed_knots = 3.0;
  v.speed_kmh = 3.0 * 1.852;
  v.mode = 'A';
  const Vtg pv = parseAs<Vtg>(writeVtg(v));
  EXPECT_NEAR(pv.speedMps(), 3.0 * kKnotToMps, 0.0005 / 3.6);
  EXPECT_TRUE(std::isnan(pv.course_magnetic_deg));

  Hdt h;
  h.heading_true_deg = 359.99;
  EXPECT_DOUBLE_EQ(parseAs<Hdt>(writeHdt(h)).heading_true_deg, 359.99);
}

// ---------------------------------------------------------------- real receiver logs

TEST(NmeaRealLogs, RtkFixedGnrmcGngga) {
  const LogResult r = readLog("rtk-fixed-gnrmc-gngga.log");
  EXPECT_EQ(r.parser.gga, 120u);
  EXPECT_EQ(r.parser.rmc, 120u);
  EXPECT_EQ(r.parser.checksum_errors, 0u);
  EXPECT_EQ(r.parser.checksum_missing, 0u);
  EXPECT_EQ(r.parser.malformed, 0u);
  EXPECT_EQ(r.parser.lines, 240u);  // CRLF gives one line each
  ASSERT_EQ(r.gga.size(), r.rmc.size());
  for (std::size_t i = 0; i < r.gga.size(); ++i) {
    const Gga& g = r.gga[i];
    EXPECT_EQ(g.quality, 4) << i;  // RTK fixed
    EXPECT_EQ(g.satellites, 12) << i;
    EXPECT_GE(g.hdop, 0.47);
    EXPECT_LE(g.hdop, 0.51);
    // Altitude MSL 419.015 .. 419.166 m over the log (RTK vertical noise of a few cm, the
    // antenna near-stationary); NavSatFix altitude adds the 47.535 m geoid separation.
    EXPECT_NEAR(g.altitude_msl_m, 419.09, 0.1);
    EXPECT_NEAR(g.ellipsoidalAltitude() - g.altitude_msl_m, 47.535, 1e-9);
    // RMC and GGA of the same epoch (RMC first) report the same fix.
    EXPECT_DOUBLE_EQ(r.rmc[i].utc_time_s, g.utc_time_s);
    EXPECT_NEAR((r.rmc[i].latitude_deg - g.latitude_deg) * kMetresPerDegree, 0.0, 1e-6);
    EXPECT_EQ(r.rmc[i].mode, 'R');
    EXPECT_EQ(r.rmc[i].nav_status, 'V');
    EXPECT_NEAR((r.rmc[i].longitude_deg - g.longitude_deg) * kMetresPerDegree, 0.0, 1e-6);
    if (i > 0) {
      EXPECT_NEAR(g.utc_time_s - r.gga[i - 1].utc_time_s, 0.5, 1e-9);  // 2 Hz
    }
  }
  ASSERT_FALSE(r.rmc.empty());
  EXPECT_EQ(r.rmc[0].year, 2020);
  EXPECT_EQ(r.rmc[0].month, 4);
  EXPECT_EQ(r.rmc[0].day, 20);
}

TEST(NmeaRealLogs, GpsdSkytraqDgps) {
  const LogResult r = readLog("gpsd-skytraq-dgps.log");
  EXPECT_EQ(r.parser.gga, 96u);
  EXPECT_EQ(r.parser.rmc, 96u);
  EXPECT_EQ(r.parser.vtg, 96u);
  EXPECT_EQ(r.parser.gst, 96u);
  EXPECT_EQ(r.parser.comments, 7u);
  EXPECT_EQ(r.parser.unsupported, 640u);  // GSV, GSA, BDGSA, BDGSV, GLL, ZDA, $PSTI
  EXPECT_EQ(r.parser.checksum_errors, 0u);
  EXPECT_EQ(r.parser.checksum_missing, 0u);
  EXPECT_EQ(r.parser.malformed, 0u);
  for (const Gga& g : r.gga) {
    EXPECT_EQ(g.quality, 2);  // DGPS
    EXPECT_GE(g.satellites, 6);
    EXPECT_NEAR(g.latitude_deg, 44.0688, 0.001);  // Bend, OR
    EXPECT_NEAR(g.longitude_deg, -121.3145, 0.001);
  }
}

TEST(NmeaRealLogs, GpsdPolarx2HasGst) {
  const LogResult r = readLog("gpsd-polarx2.log");
  EXPECT_EQ(r.parser.gga, 5u);
  EXPECT_EQ(r.parser.gst, 5u);
  EXPECT_EQ(r.parser.rmc, 5u);
  EXPECT_EQ(r.parser.vtg, 5u);
  EXPECT_EQ(r.parser.comments, 10u);  // includes a UTF-8 name: bytes >= 0x80 pass the splitter
  EXPECT_EQ(r.parser.unsupported, 55u);
  EXPECT_EQ(r.parser.checksum_errors, 0u);
  EXPECT_EQ(r.parser.malformed, 0u);
  ASSERT_EQ(r.gst.size(), 5u);
  EXPECT_DOUBLE_EQ(r.gst[0].sigma_lat_m, 317.563);
  EXPECT_DOUBLE_EQ(r.gst[0].sigma_lon_m, 10.659);
  EXPECT_DOUBLE_EQ(r.gst[0].sigma_alt_m, 180.746);
  for (const Gga& g : r.gga) {
    EXPECT_EQ(g.quality, 1);
    EXPECT_EQ(g.satellites, 3);
    EXPECT_TRUE(std::isnan(g.altitude_msl_m));  // empty altitude fields in this receiver's GGA
  }
}

TEST(NmeaRealLogs, GpsdUbloxZedF9p) {
  const LogResult r = readLog("gpsd-ublox-zed-f9p-nmea.log");
  EXPECT_EQ(r.parser.gga, 29u);
  EXPECT_EQ(r.parser.rmc, 29u);
  EXPECT_EQ(r.parser.gst, 29u);
  EXPECT_EQ(r.parser.vtg, 29u);
  EXPECT_EQ(r.parser.comments, 12u);
  EXPECT_EQ(r.parser.unsupported, 899u);
  EXPECT_EQ(r.parser.checksum_errors, 0u);
  EXPECT_EQ(r.parser.malformed, 0u);
  EXPECT_EQ(r.splitter.overlong_lines, 0u);
  for (const Gga& g : r.gga) {
    EXPECT_EQ(g.quality, 1);
    EXPECT_LT(g.latitude_deg, -45.0);  // Dunedin, southern hemisphere
  }
  ASSERT_FALSE(r.gst.empty());
  // u-blox leaves the error-ellipse fields empty and fills the per-axis sigmas.
  EXPECT_TRUE(std::isnan(r.gst[0].sigma_major_m));
  EXPECT_DOUBLE_EQ(r.gst[0].sigma_lat_m, 2.3);
  EXPECT_DOUBLE_EQ(r.gst[0].sigma_lon_m, 3.5);
  EXPECT_DOUBLE_EQ(r.gst[0].sigma_alt_m, 4.0);
}

TEST(Nmea, DamagedLinesNeverThrow) {
  // Real sentences with random byte damage (fixed seed): every line gets a status, damaged
  // ones are rejected by the checksum (a single changed byte always changes the XOR).
  const std::vector<std::string> lines = {
      "$GNGGA,092542.00,4846.4008666,N,00854.7249096,E,4,12,0.47,419.166,M,47.535,M,0.0,0000*66",
      "$GPRMC,112257.00,A,3844.24011,N,00908.43828,W,0.1,339.1,220312,5.6,E,A*26",
      "$GPGST,112257.00,0.387,317.719,3.872,1.791,317.563,10.659,180.746*61",
      "$GPVTG,339.1,T,333.5,M,0.1,N,0.1,K,A*2D"};
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> byte(1, 255);
  Parser p;
  for (int k = 0; k < 4000; ++k) {
    std::string l = lines[static_cast<std::size_t>(k) % lines.size()];
    std::uniform_int_distribution<std::size_t> where(1, l.size() - 4);  // a byte of the body
    const std::size_t i = where(rng);
    l[i] = static_cast<char>(l[i] ^ byte(rng));
    EXPECT_NO_THROW(p.parse(l));
  }
  EXPECT_EQ(p.stats().sentences, 0u);
  EXPECT_EQ(p.stats().checksum_errors + p.stats().checksum_missing, 4000u);
}
