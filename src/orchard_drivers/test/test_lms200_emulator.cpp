#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "orchard_drivers/lms200_emulator.hpp"

using namespace orchard_drivers::lms200;

namespace {
// Feeds a host request and returns the sensor's answer: ACK/NAK and decoded telegrams.
struct Answer {
  bool ack = false, nak = false;
  std::vector<Telegram> telegrams;
};
Answer ask(Lms200Emulator& emu, const Bytes& request) {
  Answer a;
  TelegramDecoder dec(kSensorAddress);
  for (const auto& e : dec.feed(emu.onHostBytes(request))) {
    if (e.type == DecoderEvent::Type::kAck) a.ack = true;
    if (e.type == DecoderEvent::Type::kNak) a.nak = true;
    if (e.type == DecoderEvent::Type::kTelegram) a.telegrams.push_back(e.telegram);
  }
  return a;
}
}  // namespace

TEST(Lms200Emulator, PlaysTheStartUpDialogue) {
  Lms200Emulator emu;
  EXPECT_EQ(emu.baud(), 9600u);
  EXPECT_FALSE(emu.streaming());

  auto a = ask(emu, requestInstallationMode("WRONG_PW"));
  ASSERT_TRUE(a.ack);
  ASSERT_EQ(a.telegrams.size(), 1u);
  EXPECT_EQ(decodeModeReply(a.telegrams[0]).result, 0x01);  // wrong password
  EXPECT_FALSE(emu.installationMode());

  // The configuration cannot be written outside installation mode.
  a = ask(emu, requestConfiguration(Configuration::defaults().forMillimetres8m()));
  ASSERT_EQ(a.telegrams.size(), 1u);
  EXPECT_FALSE(decodeConfigReply(a.telegrams[0]).accepted);

  a = ask(emu, requestInstallationMode());
  EXPECT_EQ(decodeModeReply(a.telegrams.at(0)).result, 0x00);
  EXPECT_TRUE(emu.installationMode());

  a = ask(emu, requestBaudRate(500000));
  EXPECT_EQ(decodeModeReply(a.telegrams.at(0)).result, 0x00);
  EXPECT_EQ(emu.baud(), 500000u);

  a = ask(emu, requestVariant(180, 50));
  const auto v = decodeVariantReply(a.telegrams.at(0));
  EXPECT_TRUE(v.accepted);
  EXPECT_EQ(emu.beams(), 361u);

  a = ask(emu, requestReadConfiguration());
  Configuration cfg = decodeConfigReply(a.telegrams.at(0)).config;
  a = ask(emu, requestConfiguration(cfg.forMillimetres8m()));
  EXPECT_TRUE(decodeConfigReply(a.telegrams.at(0)).accepted);
  EXPECT_EQ(emu.unit(), Unit::kMillimetre);

  EXPECT_FALSE(emu.scanTelegram(std::vector<float>(361, 2.0f)).has_value());
  a = ask(emu, requestContinuousOutput());
  EXPECT_EQ(decodeModeReply(a.telegrams.at(0)).result, 0x00);
  EXPECT_TRUE(emu.streaming());
}

TEST(Lms200Emulator, StreamsTheActiveVariantInMillimetres) {
  Lms200Emulator::Options o;
  o.streaming = true;
  o.angle_deg = 180;
  o.resolution_centideg = 50;
  o.config = Configuration::defaults().forMillimetres8m();
  Lms200Emulator emu(o);
  std::vector<float> ranges(361);
  for (std::size_t i = 0; i < ranges.size(); ++i) ranges[i] = 0.5f + 0.01f * i;
  ranges[10] = std::numeric_limits<float>::infinity();
  const auto bytes = emu.scanTelegram(ranges);
  ASSERT_TRUE(bytes);
  TelegramDecoder dec(kSensorAddress);
  const auto events = dec.feed(*bytes);
  ASSERT_EQ(events.size(), 1u);
  const ScanValues s = decodeMeasuredValues(events[0].telegram);
  ASSERT_EQ(s.ranges_m.size(), 361u);
  EXPECT_EQ(s.unit, Unit::kMillimetre);
  EXPECT_TRUE(std::isinf(s.ranges_m[10]));
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    if (i != 10) EXPECT_NEAR(s.ranges_m[i], ranges[i], 0.0005) << i;  // mm quantisation
  }
}

TEST(Lms200Emulator, RejectsWhatTheScannerRejects) {
  Lms200Emulator emu;
  auto a = ask(emu, requestVariant(100, 25));  // a valid LMS-200 variant
  EXPECT_TRUE(decodeVariantReply(a.telegrams.at(0)).accepted);
  a = ask(emu, encodeTelegram(kHostAddress, 0x3B, {0xB4, 0x00}));  // truncated variant
  EXPECT_TRUE(a.nak);
  EXPECT_TRUE(a.telegrams.empty());
  EXPECT_EQ(emu.naks(), 1u);
  // Garbage between requests does not stop the dialogue.
  Bytes noisy{0xFF, 0x13, 0x02, 0x77};
  const Bytes req = requestContinuousOutput();
  noisy.insert(noisy.end(), req.begin(), req.end());
  a = ask(emu, noisy);
  EXPECT_EQ(a.telegrams.size(), 1u);
  EXPECT_TRUE(emu.streaming());
}

TEST(Lms200Emulator, RefusesOptionsNoScannerHas) {
  Lms200Emulator::Options o;
  o.resolution_centideg = 0;
  EXPECT_THROW(Lms200Emulator{o}, std::invalid_argument);
  o = Lms200Emulator::Options{};
  o.baud = 115200;
  EXPECT_THROW(Lms200Emulator{o}, std::invalid_argument);
}
