#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "orchard_drivers/lms200_driver.hpp"
#include "orchard_drivers/lms200_emulator.hpp"

using namespace orchard_drivers::lms200;

namespace {

// A serial line between the driver and an emulated scanner. Bytes sent at a rate the other
// side is not set to arrive as garbage (a UART at the wrong speed reads noise).
struct Line {
  Lms200Driver driver;
  Lms200Emulator scanner;
  double now = 0.0;
  std::mt19937 rng{7};
  std::vector<DecodedScan> scans;
  bool plugged = true;
  double corrupt_probability = 0.0;  ///< per byte from the scanner

  Line(const DriverConfig& c, const Lms200Emulator::Options& o) : driver(c), scanner(o) {}

  Bytes garble(const Bytes& b) {
    Bytes g(b.size());
    for (auto& x : g) x = static_cast<std::uint8_t>(rng());
    return g;
  }
  void toScanner(const Bytes& b) {
    if (!plugged) return;
    const Bytes in = driver.baud() == scanner.baud() ? b : garble(b);
    const unsigned before = scanner.baud();
    Bytes reply = scanner.onHostBytes(in);
    // The reply leaves at the rate the scanner had when it answered.
    toDriver(before == driver.baud() ? reply : garble(reply));
  }
  void toDriver(Bytes b) {
    if (!plugged) return;
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (auto& x : b) {
      if (u(rng) < corrupt_probability) x ^= static_cast<std::uint8_t>(1u << (rng() % 8));
    }
    run(driver.onBytes(b.data(), b.size(), now, scans));
  }
  void run(const std::vector<Action>& actions) {
    for (const auto& a : actions) {
      if (a.type == Action::Type::kSend) toScanner(a.bytes);
    }
  }
  // Advances time; the scanner streams at 37.5 Hz when asked to.
  void advance(double seconds, const std::vector<float>& ranges) {
    const double end = now + seconds;
    double next_scan = now;
    while (now < end) {
      now += 0.01;
      run(driver.onTick(now));
      if (now >= next_scan) {
        next_scan += 1.0 / 37.5;
        if (auto t = scanner.scanTelegram(ranges)) {
          toDriver(scanner.baud() == driver.baud() ? *t : garble(*t));
        }
      }
    }
  }
};

std::vector<float> pattern(std::size_t n) {
  std::vector<float> r(n);
  for (std::size_t i = 0; i < n; ++i) r[i] = 1.0f + 0.02f * static_cast<float>(i % 200);
  r[5] = std::numeric_limits<float>::infinity();
  return r;
}

}  // namespace

TEST(Lms200Driver, ConfiguresAPoweredUpScannerAndStreams) {
  DriverConfig c;                           // 500 kbaud, 180 deg / 0.5 deg, mm
  Line line(c, Lms200Emulator::Options{});  // power-up: 9600 baud, 1 deg, cm, not streaming
  line.run(line.driver.start(0.0));
  line.advance(3.0, pattern(361));
  EXPECT_EQ(line.driver.state(), DriverState::kStreaming) << stateName(line.driver.state());
  EXPECT_EQ(line.scanner.baud(), 500000u);
  EXPECT_EQ(line.driver.baud(), 500000u);
  EXPECT_EQ(line.scanner.beams(), 361u);
  EXPECT_EQ(line.scanner.unit(), Unit::kMillimetre);
  ASSERT_GT(line.scans.size(), 50u);  // ~2.5 s of 37.5 Hz after the dialogue
  const auto& s = line.scans.back().values;
  ASSERT_EQ(s.ranges_m.size(), 361u);
  const auto want = pattern(361);
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (std::isinf(want[i])) {
      EXPECT_TRUE(std::isinf(s.ranges_m[i]));  // REP-117: no return
    } else {
      EXPECT_NEAR(s.ranges_m[i], want[i], 0.0005) << i;  // mm resolution
    }
  }
  EXPECT_NEAR(s.first_angle_rad, -M_PI / 2.0, 1e-9);
  EXPECT_NEAR(s.angle_increment_rad, M_PI / 360.0, 1e-9);
  // Age: 732 telegram bytes at 500 kbaud (14.6 ms) + 1.5 mirror turns at 75 Hz (20 ms).
  EXPECT_NEAR(line.scans.back().age_s, (4 + 2 + 1 + 2 + 722 + 1) * 10.0 / 500000 + 1.5 / 75.0,
              1e-3);
}

TEST(Lms200Driver, FindsAScannerAlreadyAtTheTargetRateAndStreaming) {
  Lms200Emulator::Options o;
  o.baud = 500000;
  o.streaming = true;
  o.resolution_centideg = 50;
  Line line(DriverConfig{}, o);
  line.run(line.driver.start(0.0));
  line.advance(3.0, pattern(361));
  EXPECT_EQ(line.driver.state(), DriverState::kStreaming);
  EXPECT_EQ(line.driver.stats().restarts, 0u);
  EXPECT_GT(line.scans.size(), 50u);
}

TEST(Lms200Driver, SurvivesCorruptedBytesAndCountsThem) {
  Line line(DriverConfig{}, Lms200Emulator::Options{});
  line.corrupt_probability = 2e-4;  // ~14 % of 732-byte telegrams hit
  line.run(line.driver.start(0.0));
  line.advance(8.0, pattern(361));
  EXPECT_EQ(line.driver.state(), DriverState::kStreaming);
  EXPECT_GT(line.driver.decoderStats().crc_errors, 0u);
  EXPECT_GT(line.scans.size(), 150u);  // most of the ~280 scans survive
}

TEST(Lms200Driver, StartsOverAfterTheScannerWasReplugged) {
  Line line(DriverConfig{}, Lms200Emulator::Options{});
  line.run(line.driver.start(0.0));
  line.advance(3.0, pattern(361));
  ASSERT_EQ(line.driver.state(), DriverState::kStreaming);
  const auto before = line.scans.size();
  line.plugged = false;  // power cycle: the scanner comes back at 9600, not streaming
  line.advance(2.0, pattern(361));
  line.scanner = Lms200Emulator(Lms200Emulator::Options{});
  line.plugged = true;
  line.advance(6.0, pattern(361));
  EXPECT_EQ(line.driver.state(), DriverState::kStreaming) << stateName(line.driver.state());
  EXPECT_GE(line.driver.stats().restarts, 1u);
  EXPECT_GT(line.scans.size(), before + 50);
}

TEST(Lms200Driver, NoScannerMeansRetriesNotAHang) {
  Line line(DriverConfig{}, Lms200Emulator::Options{});
  line.plugged = false;
  line.run(line.driver.start(0.0));
  line.advance(10.0, pattern(361));
  EXPECT_NE(line.driver.state(), DriverState::kStreaming);
  EXPECT_GT(line.driver.stats().timeouts, 8u);  // 4 rates x 3 tries x 0.3 s, then backoff
  EXPECT_GE(line.driver.stats().restarts, 1u);
  EXPECT_TRUE(line.scans.empty());
}

TEST(Lms200Driver, StreamOnlyModeSendsNothing) {
  DriverConfig c;
  c.configure = false;
  Lms200Emulator::Options o;
  o.baud = 500000;
  o.streaming = true;
  o.resolution_centideg = 50;
  o.config = Configuration::defaults().forMillimetres8m();
  Line line(c, o);
  const auto actions = line.driver.start(0.0);
  ASSERT_EQ(actions.size(), 1u);
  EXPECT_EQ(actions[0].type, Action::Type::kSetBaud);
  line.advance(1.0, pattern(361));
  EXPECT_EQ(line.scanner.requests(), 0u);
  EXPECT_GE(line.scans.size(), 36u);
}

TEST(Lms200Driver, ValidatesItsConfiguration) {
  DriverConfig c;
  c.baud = 115200;
  EXPECT_NE(validate(c).find("115200"), std::string::npos);
  c = DriverConfig{};
  c.resolution_centideg = 25;
  EXPECT_NE(validate(c).find("0.25"), std::string::npos);
  c = DriverConfig{};
  c.password = "short";
  EXPECT_NE(validate(c).find("short"), std::string::npos);
  EXPECT_EQ(validate(DriverConfig{}), "");
}
