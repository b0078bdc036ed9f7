#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <sstream>

#include "orchard_drivers/nmea.hpp"
#include "orchard_sim/serial_emulation.hpp"

using namespace orchard_sim;
namespace lms = orchard_drivers::lms200;
namespace nmea = orchard_drivers::nmea;
using orchard_drivers::IoStatus;
using orchard_drivers::SerialPort;

namespace {
constexpr double kEpoch = 1781517600.0;  // 2026-06-15 10:00:00 UTC

std::vector<nmea::Sentence> parseAll(const std::string& text) {
  std::vector<nmea::Sentence> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto r = nmea::parseLine(line);
    EXPECT_EQ(r.status, nmea::LineStatus::kSentence) << line;
    if (r.sentence) out.push_back(*r.sentence);
  }
  return out;
}
}  // namespace

TEST(NmeaSentences, CarryTheFixAsAReceiverWould) {
  const orchard_map::UtmDatum datum(32, true, 706300.0, 6172500.0);
  GpsFixData fix;
  fix.stamp = 3725.5;  // 11:02:05.5
  fix.valid = true;
  fix.position = {12.0, 40.0};
  fix.altitude = 70.25;
  fix.quality = 4;
  fix.satellites = 13;
  fix.hdop = 0.6;
  fix.sigma_east = 0.02;
  fix.sigma_north = 0.03;
  fix.sigma_up = 0.05;
  TractorState truth;
  truth.yaw = M_PI / 2.0;  // grid north
  truth.speed = 1.5;
  const auto sentences = parseAll(nmeaSentences(fix, truth, datum, 39.0, kEpoch));
  ASSERT_EQ(sentences.size(), 4u);
  const auto& gga = std::get<nmea::Gga>(sentences[0]);
  const auto ll = datum.mapToWgs84(fix.position);
  // 7 decimals of arc minutes: 1e-7' = 1.7e-9 deg, about 0.2 mm.
  EXPECT_NEAR(gga.latitude_deg, ll.latitude, 1e-8);
  EXPECT_NEAR(gga.longitude_deg, ll.longitude, 1e-8);
  EXPECT_EQ(gga.quality, 4);
  EXPECT_EQ(gga.satellites, 13);
  EXPECT_NEAR(gga.ellipsoidalAltitude(), 70.25, 0.01);
  EXPECT_NEAR(gga.utc_time_s, 11 * 3600 + 2 * 60 + 5.5, 0.006);
  const auto& rmc = std::get<nmea::Rmc>(sentences[1]);
  EXPECT_TRUE(rmc.valid);
  EXPECT_EQ(rmc.year, 2026);
  EXPECT_EQ(rmc.month, 6);
  EXPECT_EQ(rmc.day, 15);
  // Driving grid north: the true course is the meridian convergence (east of zone 32's CM).
  EXPECT_NEAR(rmc.course_deg, datum.convergenceDeg(fix.position), 0.1);
  EXPECT_NEAR(rmc.speed_mps, 1.5, 0.01);
  const auto& gst = std::get<nmea::Gst>(sentences[2]);
  EXPECT_NEAR(gst.sigma_lat_m, 0.03, 0.001);
  EXPECT_NEAR(gst.sigma_lon_m, 0.02, 0.001);
  EXPECT_NEAR(gst.sigma_alt_m, 0.05, 0.001);
}

TEST(NmeaSentences, NoFixHasNoPosition) {
  const orchard_map::UtmDatum datum(32, true, 706300.0, 6172500.0);
  GpsFixData fix;
  fix.quality = 0;
  fix.satellites = 3;
  const auto sentences = parseAll(nmeaSentences(fix, TractorState{}, datum, 39.0, kEpoch));
  ASSERT_EQ(sentences.size(), 3u);  // no GST without a solution
  EXPECT_FALSE(std::get<nmea::Gga>(sentences[0]).hasPosition());
  EXPECT_FALSE(std::get<nmea::Rmc>(sentences[1]).valid);
}

TEST(SerialEmulation, ScannerAnswersTheDriverAndStreamsAfterTheRequest) {
  const std::string link = "/tmp/orchard_test_lms_" + std::to_string(::getpid());
  SerialEmulation emu(link, "", lms::Lms200Emulator::Options{});
  SerialPort port;
  ASSERT_TRUE(port.open(link, 9600)) << port.error();
  LaserScanData scan;
  scan.ranges.assign(181, 3.0f);
  emu.onScan(scan);  // not streaming yet: nothing written
  EXPECT_EQ(emu.scansWritten(), 0u);

  lms::TelegramDecoder dec(lms::kSensorAddress);
  auto exchange = [&](const lms::Bytes& request) {
    EXPECT_EQ(port.write(request, 100), IoStatus::kOk);
    std::vector<lms::DecoderEvent> events;
    for (int i = 0; i < 20 && events.size() < 2; ++i) {
      emu.poll();
      std::vector<std::uint8_t> in;
      port.read(in, 20);
      auto e = dec.feed(in);
      events.insert(events.end(), e.begin(), e.end());
    }
    return events;
  };
  auto ev = exchange(lms::requestContinuousOutput());
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].type, lms::DecoderEvent::Type::kAck);
  EXPECT_EQ(ev[1].telegram.command, lms::cmd::kModeReply);
  EXPECT_TRUE(emu.scanner().streaming());

  scan.stamp = 10.0;
  emu.onScan(scan);
  // Sent once swept (half a turn at 75 Hz for 180 deg / 1 deg) and transmitted (STX, ADR,
  // LEN, CMD, count word, 181 values, status, CRC = 372 bytes at 9600 baud, 10 bits each).
  const double due = 10.0 + 0.5 / 75.0 + (4 + 1 + 2 + 2 * 181 + 1 + 2) * 10.0 / 9600.0;
  emu.advance(due - 0.001);
  EXPECT_EQ(emu.scansWritten(), 0u);
  emu.advance(due + 0.001);
  EXPECT_EQ(emu.scansWritten(), 1u);
  std::vector<std::uint8_t> in;
  std::vector<lms::DecoderEvent> got;
  for (int i = 0; i < 20 && got.empty(); ++i) {
    in.clear();
    port.read(in, 20);
    got = dec.feed(in);
  }
  ASSERT_EQ(got.size(), 1u);
  const auto values = lms::decodeMeasuredValues(got[0].telegram);
  ASSERT_EQ(values.ranges_m.size(), 181u);      // power-up variant 180 deg / 1 deg
  EXPECT_NEAR(values.ranges_m[90], 3.0, 0.01);  // cm units at power-up
  ::unlink(link.c_str());
}
