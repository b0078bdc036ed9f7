// Regression tests for the defects the libFuzzer targets (src/orchard_drivers/fuzz/, run with
// scripts/fuzz) found in the drivers core, each with the (minimised) input inline.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <variant>

#include "orchard_drivers/nmea.hpp"

using namespace orchard_drivers::nmea;

namespace {

/// Body with its checksum, without CRLF.
std::string withChecksum(const std::string& body) {
  const std::string s = sentence(body);
  return s.substr(0, s.size() - 2);
}

}  // namespace

// fuzz_nmea: a parsed number of more than 47 characters (here a 48-digit GST rms, 4.4e46 m)
// was written back cut to the writer's 48-byte buffer, i.e. as a number 1000 times smaller
// and without its decimals. The writer must write what it was given.
TEST(FuzzRegressions, NmeaWriterKeepsEveryDigitOfALargeValue) {
  const std::string digits = "0" + std::string(47, '4');
  const ParseResult r = parseLine(withChecksum("GPGST,," + digits + ",,,,,,"));
  ASSERT_EQ(r.status, LineStatus::kSentence) << r.error;
  const Gst parsed = std::get<Gst>(*r.sentence);
  ASSERT_NEAR(parsed.rms, 4.444444444444444e46, 1e32);

  const std::string written = writeGst(parsed);
  const ParseResult back = parseLine(written);
  ASSERT_EQ(back.status, LineStatus::kSentence) << written << ": " << back.error;
  // The writer prints 3 decimals of the exact binary value, and the parser reads the nearest
  // double back: the same double.
  EXPECT_EQ(std::get<Gst>(*back.sentence).rms, parsed.rms) << written;
  // The rms field: 47 integer digits, '.', 3 decimals (it was cut to 47 characters).
  const std::size_t start = written.find("GST,,") + 5;
  EXPECT_EQ(written.find(',', start) - start, 51u) << written;
}

// The same defect in every writer that prints numbers: the largest finite double.
TEST(FuzzRegressions, NmeaWritersRoundTripTheLargestDouble) {
  const double big = 1.7976931348623157e308;
  Gga g;
  g.altitude_msl_m = big;
  g.hdop = big;
  const ParseResult r = parseLine(writeGga(g));
  ASSERT_EQ(r.status, LineStatus::kSentence) << r.error;
  EXPECT_EQ(std::get<Gga>(*r.sentence).altitude_msl_m, big);
  EXPECT_EQ(std::get<Gga>(*r.sentence).hdop, big);

  Vtg v;
  v.speed_knots = big;
  const ParseResult rv = parseLine(writeVtg(v));
  ASSERT_EQ(rv.status, LineStatus::kSentence) << rv.error;
  EXPECT_EQ(std::get<Vtg>(*rv.sentence).speed_knots, big);
}

// fuzz_nmea (write/parse round trip): an RMC with a navigational status (NMEA 4.1 field 13)
// but an empty mode field was written without both fields, i.e. the status was lost.
TEST(FuzzRegressions, NmeaRmcWriterKeepsTheNavigationalStatusWithoutAMode) {
  const ParseResult r = parseLine(withChecksum("GPRMC,,V,,,,,,,,,,,S"));
  ASSERT_EQ(r.status, LineStatus::kSentence) << r.error;
  const Rmc parsed = std::get<Rmc>(*r.sentence);
  ASSERT_EQ(parsed.mode, '\0');
  ASSERT_EQ(parsed.nav_status, 'S');

  const std::string written = writeRmc(parsed);
  const ParseResult back = parseLine(written);
  ASSERT_EQ(back.status, LineStatus::kSentence) << written << ": " << back.error;
  EXPECT_EQ(std::get<Rmc>(*back.sentence).mode, '\0') << written;
  EXPECT_EQ(std::get<Rmc>(*back.sentence).nav_status, 'S') << written;
}
