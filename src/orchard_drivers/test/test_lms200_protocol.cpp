// SICK LMS-200 telegram codec: CRC against published telegrams, the start-up dialogue
// requests, the sensor replies, reply 0xB0 with its special codes, and the streaming decoder
// on randomly split, garbled and corrupted streams.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "orchard_drivers/lms200_protocol.hpp"

using namespace orchard_drivers::lms200;

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

Bytes hexBytes(const std::string& s) {
  Bytes b;
  for (std::size_t i = 0; i + 1 < s.size();) {
    if (s[i] == ' ') {
      ++i;
      continue;
    }
    b.push_back(static_cast<std::uint8_t>(std::stoi(s.substr(i, 2), nullptr, 16)));
    i += 2;
  }
  return b;
}

Telegram decodeOne(const Bytes& bytes, std::optional<std::uint8_t> address = kSensorAddress) {
  TelegramDecoder d(address);
  const auto events = d.feed(bytes);
  EXPECT_EQ(events.size(), 1u);
  EXPECT_EQ(d.buffered(), 0u);
  if (events.empty() || events[0].type != DecoderEvent::Type::kTelegram) return {};
  return events[0].telegram;
}

}  // namespace

// ---------------------------------------------------------------- CRC and framing

TEST(Lms200Crc, PublishedTelegrams) {
  // Telegram listing examples: continuous output request and installation mode with the
  // password SICK_LMS. The CRC bytes are the last two, little-endian.
  EXPECT_EQ(requestContinuousOutput(), hexBytes("02 00 02 00 20 24 34 08"));
  EXPECT_EQ(crc16(hexBytes("02 00 02 00 20 24")), 0x0834);
  EXPECT_EQ(requestInstallationMode(), hexBytes("02 00 0A 00 20 00 53 49 43 4B 5F 4C 4D 53 BE C5"));
  EXPECT_EQ(crc16(hexBytes("02 00 0A 00 20 00 53 49 43 4B 5F 4C 4D 53")), 0xC5BE);
}

TEST(Lms200Crc, IsNotTheTextbookCrc16) {
  // The textbook reflected CRC-16/ARC (poly 0x8005) of "123456789" is 0xBB3D; SICK's
  // shift-register form mixes two bytes per step and must give something else, otherwise we
  // would have implemented the wrong algorithm and the published telegrams above would fail.
  const std::string s = "123456789";
  const Bytes b(s.begin(), s.end());
  EXPECT_NE(crc16(b), 0xBB3D);
  // A single-byte change anywhere changes the CRC (no blind spots in a short telegram).
  const Bytes t = requestInstallationMode();
  for (std::size_t i = 0; i + 2 < t.size(); ++i) {
    Bytes c(t.begin(), t.end() - 2);
    c[i] ^= 0x01;
    EXPECT_NE(crc16(c), crc16(Bytes(t.begin(), t.end() - 2))) << "byte " << i;
  }
}

TEST(Lms200Framing, EncodeLayoutAndBounds) {
  const Bytes t = encodeTelegram(0x80, 0xA0, {0x00, 0x10});
  ASSERT_EQ(t.size(), 4u + 3u + 2u);
  EXPECT_EQ(t[0], kStx);
  EXPECT_EQ(t[1], 0x80);
  EXPECT_EQ(t[2], 3);  // LEN = CMD + 2 data bytes, little-endian
  EXPECT_EQ(t[3], 0);
  EXPECT_EQ(t[4], 0xA0);
  // Maximum: LEN 806 -> 812 bytes in all; one more byte is rejected.
  EXPECT_EQ(encodeTelegram(0x80, 0xB0, Bytes(kMaxLength - 1, 0)).size(), kMaxTelegramSize);
  EXPECT_THROW(encodeTelegram(0x80, 0xB0, Bytes(kMaxLength, 0)), std::invalid_argument);
}

// ---------------------------------------------------------------- start-up dialogue requests

TEST(Lms200Requests, BaudRates) {
  EXPECT_EQ(requestBaudRate(38400)[5], 0x40);
  EXPECT_EQ(requestBaudRate(19200)[5], 0x41);
  EXPECT_EQ(requestBaudRate(9600)[5], 0x42);
  EXPECT_EQ(requestBaudRate(500000)[5], 0x48);
  EXPECT_THROW(requestBaudRate(115200), std::invalid_argument);
  for (unsigned b : {9600u, 19200u, 38400u, 500000u}) {
    const Telegram t = decodeOne(requestBaudRate(b), kHostAddress);
    EXPECT_EQ(t.command, cmd::kModeChange);
    EXPECT_EQ(baudFromModeByte(t.data.at(0)), b);
  }
}

TEST(Lms200Requests, Variant) {
  // 0x3B, angle 180 = B4 00, resolution 50 = 32 00 (1/100 deg), little-endian.
  const Bytes v = requestVariant(180, 50);
  EXPECT_EQ(Bytes(v.begin(), v.end() - 2), hexBytes("02 00 05 00 3B B4 00 32 00"));
  const HostRequest r = decodeHostRequest(decodeOne(requestVariant(180, 100), kHostAddress));
  EXPECT_EQ(r.kind, HostRequest::Kind::kSetVariant);
  EXPECT_EQ(r.angle_deg, 180u);
  EXPECT_EQ(r.resolution_centideg, 100u);
  EXPECT_THROW(requestVariant(180, 25), std::invalid_argument);  // 0.25 deg only over 100 deg
  EXPECT_THROW(requestVariant(90, 100), std::invalid_argument);
}

TEST(Lms200Requests, InstallationModeAndContinuousOutput) {
  HostRequest r = decodeHostRequest(decodeOne(requestInstallationMode(), kHostAddress));
  EXPECT_EQ(r.kind, HostRequest::Kind::kModeChange);
  EXPECT_EQ(r.mode, mode::kInstallation);
  EXPECT_EQ(r.password, "SICK_LMS");
  EXPECT_THROW(requestInstallationMode("SICK"), std::invalid_argument);
  r = decodeHostRequest(decodeOne(requestContinuousOutput(), kHostAddress));
  EXPECT_EQ(r.mode, mode::kContinuousAll);
  r = decodeHostRequest(decodeOne(requestStopContinuousOutput(), kHostAddress));
  EXPECT_EQ(r.mode, mode::kStopContinuous);
}

TEST(Lms200Requests, ConfigurationBytes) {
  const Configuration c = Configuration::defaults();
  const Bytes t = requestConfiguration(c);
  // STX ADR LEN(35 = 0x23) 0x77 + 34 bytes + CRC.
  ASSERT_EQ(t.size(), 4u + 35u + 2u);
  EXPECT_EQ(t[2], 35);
  EXPECT_EQ(t[4], cmd::kSetConfig);
  const Bytes expected = hexBytes(
      "00 00 00 00 00 00 01 00 00 02 02 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 "
      "00 00 00 00 00");
  EXPECT_EQ(Bytes(t.begin() + 5, t.end() - 2), expected);
  EXPECT_EQ(c.measuringUnits(), Configuration::kUnitsMm);
  EXPECT_EQ(c.measuringMode(), Configuration::kMode8mFieldsAbDazzle);

  // Read-modify-write: only mode, units and the real-time-index bit change.
  Configuration sensor;
  for (std::size_t i = 0; i < Configuration::kSize; ++i)
    sensor.bytes[i] = static_cast<std::uint8_t>(0x30 + i);
  sensor.bytes[Configuration::kAvailability] = 0x03;  // highest availability + real-time indices
  const Configuration mm = sensor.forMillimetres8m();
  for (std::size_t i = 0; i < Configuration::kSize; ++i) {
    if (i == Configuration::kMeasuringMode) {
      EXPECT_EQ(mm.bytes[i], 0x00);
    } else if (i == Configuration::kMeasuringUnits) {
      EXPECT_EQ(mm.bytes[i], 0x01);
    } else if (i == Configuration::kAvailability) {
      EXPECT_EQ(mm.bytes[i], 0x01);
    } else {
      EXPECT_EQ(mm.bytes[i], sensor.bytes[i]) << "byte " << i;
    }
  }
  const HostRequest r = decodeHostRequest(decodeOne(requestConfiguration(mm), kHostAddress));
  EXPECT_EQ(r.kind, HostRequest::Kind::kSetConfig);
  EXPECT_EQ(r.config, mm);
  EXPECT_EQ(decodeOne(requestReadConfiguration(), kHostAddress).command, cmd::kReadConfig);
}

// ---------------------------------------------------------------- sensor replies

TEST(Lms200Replies, RoundTrips) {
  const ModeReply m = decodeModeReply(decodeOne(encodeModeReply(0x01, 0x10)));
  EXPECT_EQ(m.result, 0x01);  // wrong password
  EXPECT_EQ(m.status, 0x10);

  const VariantReply v = decodeVariantReply(decodeOne(encodeVariantReply(true, 100, 25)));
  EXPECT_TRUE(v.accepted);
  EXPECT_EQ(v.angle_deg, 100u);
  EXPECT_EQ(v.resolution_centideg, 25u);
  EXPECT_FALSE(decodeVariantReply(decodeOne(encodeVariantReply(false, 180, 100))).accepted);

  Configuration c = Configuration::defaults();
  c.bytes[0] = 0x0A;
  const ConfigReply read = decodeConfigReply(decodeOne(encodeReadConfigReply(c, 0x00)));
  EXPECT_EQ(read.config, c);
  const ConfigReply set = decodeConfigReply(decodeOne(encodeSetConfigReply(true, c, 0x00)));
  EXPECT_TRUE(set.accepted);
  EXPECT_EQ(set.config, c);
  EXPECT_FALSE(decodeConfigReply(decodeOne(encodeSetConfigReply(false, c))).accepted);
}

TEST(Lms200Replies, WrongCommandOrLengthNamesTheField) {
  Telegram t{kSensorAddress, cmd::kModeReply, {0x00}};  // status byte missing
  try {
    decodeModeReply(t);
    FAIL() << "short 0xA0 accepted";
  } catch (const ProtocolError& e) {
    EXPECT_NE(std::string(e.what()).find("0xA0: field length: value 2"), std::string::npos)
        << e.what();
  }
  t = Telegram{kSensorAddress, cmd::kVariantReply, {1, 0xB4, 0, 0x64, 0, 0}};
  EXPECT_THROW(decodeModeReply(t), ProtocolError);
  EXPECT_THROW(decodeMeasuredValues(t), ProtocolError);
}

// ---------------------------------------------------------------- reply 0xB0

TEST(Lms200MeasuredValues, SpecialCodesFollowRep117) {
  // 8 m / mm mode: 13-bit field, codes 8183..8191.
  EXPECT_FLOAT_EQ(rawToMetres(0, Unit::kMillimetre), 0.0f);
  EXPECT_FLOAT_EQ(rawToMetres(8182, Unit::kMillimetre), 8.182f);  // largest distance
  EXPECT_TRUE(std::isinf(rawToMetres(8191, Unit::kMillimetre)));  // no return -> +Inf
  EXPECT_GT(rawToMetres(8191, Unit::kMillimetre), 0.0f);
  EXPECT_TRUE(std::isinf(rawToMetres(8183, Unit::kMillimetre)));  // > maximum -> +Inf
  for (std::uint16_t raw : {8184, 8185, 8186, 8187, 8188, 8189, 8190})
    EXPECT_TRUE(std::isnan(rawToMetres(raw, Unit::kMillimetre))) << raw;
  EXPECT_EQ(specialRaw(SpecialCode::kNotValid), 8191);
  EXPECT_EQ(specialRaw(SpecialCode::kDazzling), 8190);
  EXPECT_EQ(specialRaw(SpecialCode::kAboveMaximum), 8183);
  EXPECT_EQ(specialRaw(SpecialCode::kNotValid, RangeBits::k15), 32767);
  // cm unit (80 m mode): same 13-bit codes, distances x10.
  EXPECT_FLOAT_EQ(rawToMetres(1234, Unit::kCentimetre), 12.34f);
  EXPECT_TRUE(std::isinf(rawToMetres(8191, Unit::kCentimetre)));
}

TEST(Lms200MeasuredValues, RoundTripWithSpecialCodes) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> range(0.0f, 8.1f);
  std::vector<float> ranges(361);
  for (float& r : ranges) r = range(rng);
  ranges[0] = kInf;    // no return
  ranges[10] = kNaN;   // invalid
  ranges[20] = 9.5f;   // beyond the 8 m range
  ranges[30] = -0.1f;  // impossible -> invalid
  EncodeOptions eo;
  eo.status = 0x00;
  const Bytes bytes = encodeMeasuredValues(ranges, eo);
  ASSERT_EQ(bytes.size(), 4u + 1u + 2u + 2u * 361u + 1u + 2u);
  const ScanValues s = decodeMeasuredValues(decodeOne(bytes));
  ASSERT_EQ(s.ranges_m.size(), 361u);
  EXPECT_EQ(s.unit, Unit::kMillimetre);
  EXPECT_EQ(s.angle_deg, 180u);  // inferred from 361 values
  EXPECT_EQ(s.resolution_centideg, 50u);
  EXPECT_NEAR(s.first_angle_rad, -M_PI / 2, 1e-12);
  EXPECT_NEAR(s.angle_increment_rad, 0.5 * M_PI / 180.0, 1e-12);
  EXPECT_EQ(s.no_return, 2u);
  EXPECT_EQ(s.invalid, 2u);
  EXPECT_TRUE(std::isinf(s.ranges_m[0]));
  EXPECT_TRUE(std::isnan(s.ranges_m[10]));
  EXPECT_TRUE(std::isinf(s.ranges_m[20]));
  EXPECT_TRUE(std::isnan(s.ranges_m[30]));
  EXPECT_EQ(s.raw[10], 8190);  // default invalid code: dazzling
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    if (i % 10 == 0 && i <= 30) continue;
    // mm quantisation: at most half a millimetre (+ float rounding).
    EXPECT_NEAR(s.ranges_m[i], ranges[i], 0.5e-3 + 1e-6) << i;
  }
}

TEST(Lms200MeasuredValues, CountWordFlagsAndStatus) {
  // 100 deg / 1 deg interlaced: partial scan 2 starts 0.5 deg later; cm unit; status 0x80.
  EncodeOptions eo;
  eo.unit = Unit::kCentimetre;
  eo.partial_scan_index = 2;
  eo.status = 0x80;
  std::vector<std::uint16_t> raw(101, 250);                            // 2.5 m
  raw[3] = static_cast<std::uint16_t>(250 | (1u << 13) | (1u << 15));  // field A + dazzle flags
  const Bytes bytes = encodeMeasuredValuesRaw(raw, eo);
  const Telegram t = decodeOne(bytes);
  EXPECT_EQ(t.data[0] | (t.data[1] << 8), 101 | (2 << 11) | (0 << 14));
  const ScanValues s = decodeMeasuredValues(t);
  EXPECT_EQ(s.unit, Unit::kCentimetre);
  EXPECT_EQ(s.partial_scan_index, 2);
  EXPECT_EQ(s.status, 0x80);
  EXPECT_EQ(s.angle_deg, 100u);
  EXPECT_NEAR(s.first_angle_rad, (-50.0 + 0.5) * M_PI / 180.0, 1e-12);
  EXPECT_FLOAT_EQ(s.ranges_m[3], 2.5f);  // flags do not change the distance
  EXPECT_EQ(s.flags[3], 0x5);
  EXPECT_EQ(s.flags[4], 0x0);
}

TEST(Lms200MeasuredValues, MaximumTelegramAndInconsistentCounts) {
  // 100 deg at 0.25 deg: 401 values, the 812-byte maximum telegram.
  const Bytes big = encodeMeasuredValues(std::vector<float>(401, 1.0f));
  EXPECT_EQ(big.size(), kMaxTelegramSize);
  const ScanValues s = decodeMeasuredValues(decodeOne(big));
  EXPECT_EQ(s.resolution_centideg, 25u);
  EXPECT_THROW(encodeMeasuredValues(std::vector<float>(402, 1.0f)), std::invalid_argument);

  // Count word says 181 values but 180 are present.
  Telegram t = decodeOne(encodeMeasuredValues(std::vector<float>(181, 1.0f)));
  t.data.erase(t.data.begin() + 2, t.data.begin() + 4);
  EXPECT_THROW(decodeMeasuredValues(t), ProtocolError);
  // Reserved unit bits 10.
  t = decodeOne(encodeMeasuredValues(std::vector<float>(181, 1.0f)));
  t.data[1] = static_cast<std::uint8_t>(t.data[1] | 0x80);
  EXPECT_THROW(decodeMeasuredValues(t), ProtocolError);
  // A count that fits no variant, and one that contradicts the configured variant.
  t = decodeOne(encodeMeasuredValues(std::vector<float>(150, 1.0f)));
  EXPECT_THROW(decodeMeasuredValues(t), ProtocolError);
  DecodeOptions o;
  o.angle_deg = 180;
  o.resolution_centideg = 50;
  t = decodeOne(encodeMeasuredValues(std::vector<float>(181, 1.0f)));
  EXPECT_THROW(decodeMeasuredValues(t, o), ProtocolError);
  o.resolution_centideg = 100;
  EXPECT_EQ(decodeMeasuredValues(t, o).ranges_m.size(), 181u);
}

// ---------------------------------------------------------------- streaming decoder

TEST(Lms200Decoder, ByteByByte) {
  const Bytes t = encodeModeReply(0x00);
  TelegramDecoder d;
  for (std::size_t i = 0; i + 1 < t.size(); ++i) EXPECT_TRUE(d.feed(&t[i], 1).empty()) << i;
  const auto e = d.feed(&t.back(), 1);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].telegram.command, cmd::kModeReply);
  EXPECT_EQ(d.stats().telegrams, 1u);
  EXPECT_EQ(d.stats().garbage_bytes, 0u);
}

TEST(Lms200Decoder, AckNakOnlyWhileInSync) {
  TelegramDecoder d;
  auto e = d.feed(Bytes{kAck});
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].type, DecoderEvent::Type::kAck);
  e = d.feed(Bytes{kNak});
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].type, DecoderEvent::Type::kNak);
  // Garbage: the decoder hunts, and a 0x06 there is not an acknowledgement.
  e = d.feed(Bytes{0x55, kAck});
  EXPECT_TRUE(e.empty());
  EXPECT_EQ(d.stats().garbage_bytes, 2u);
  EXPECT_EQ(d.stats().resyncs, 1u);
  // A valid telegram restores sync: ACK then reply, as the sensor answers a request.
  Bytes stream{};
  const Bytes reply = encodeModeReply(0x00);
  stream.insert(stream.end(), reply.begin(), reply.end());
  stream.push_back(kAck);
  stream.insert(stream.end(), reply.begin(), reply.end());
  e = d.feed(stream);
  ASSERT_EQ(e.size(), 3u);
  EXPECT_EQ(e[1].type, DecoderEvent::Type::kAck);
  EXPECT_EQ(d.stats().acks, 2u);
  EXPECT_EQ(d.stats().naks, 1u);
}

TEST(Lms200Decoder, BadCrcIsCountedAndNeighboursSurvive) {
  const Bytes good1 = encodeModeReply(0x00, 0x00);
  Bytes bad = encodeVariantReply(true, 180, 50);
  bad[6] ^= 0x40;  // a data byte
  const Bytes good2 = encodeVariantReply(true, 180, 100);
  Bytes stream = good1;
  stream.insert(stream.end(), bad.begin(), bad.end());
  stream.insert(stream.end(), good2.begin(), good2.end());
  TelegramDecoder d;
  const auto e = d.feed(stream);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(encodeTelegram(e[0].telegram), good1);
  EXPECT_EQ(encodeTelegram(e[1].telegram), good2);
  EXPECT_EQ(d.stats().crc_errors, 1u);
  EXPECT_EQ(d.stats().garbage_bytes, bad.size());  // the whole damaged telegram is dropped
  EXPECT_EQ(d.stats().resyncs, 1u);
}

TEST(Lms200Decoder, LengthBoundsAndFalseStx) {
  TelegramDecoder d;
  const Bytes good = encodeModeReply(0x00);
  // STX + sensor address + LEN 807 (> 806): rejected at once, the next telegram decodes.
  Bytes stream{kStx, kSensorAddress, 0x27, 0x03};
  stream.insert(stream.end(), good.begin(), good.end());
  auto e = d.feed(stream);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(d.stats().length_errors, 1u);
  // LEN 0 is no telegram either (there is always a command byte).
  e = d.feed(Bytes{kStx, kSensorAddress, 0x00, 0x00});
  EXPECT_EQ(d.stats().length_errors, 2u);
  // A false STX with a plausible length (800) swallows the next telegrams until 806 bytes have
  // arrived; then its CRC fails and the swallowed telegrams are recovered from the buffer.
  d.reset();
  stream = {kStx, kSensorAddress, 0x20, 0x03};
  for (int i = 0; i < 5; ++i) stream.insert(stream.end(), good.begin(), good.end());
  e = d.feed(stream);
  EXPECT_TRUE(e.empty());  // still waiting for the 806 bytes of the candidate
  e = d.feed(Bytes(kMaxTelegramSize, 0x00));
  EXPECT_EQ(e.size(), 5u);
  EXPECT_EQ(d.stats().crc_errors, 1u);
  // An unexpected address after STX is rejected without waiting.
  const auto before = d.stats().address_errors;
  d.feed(Bytes{kStx, 0x33});
  EXPECT_EQ(d.stats().address_errors, before + 1);
  EXPECT_EQ(d.buffered(), 0u);
}

TEST(Lms200Decoder, RandomSplitsGarbageAndCorruption) {
  std::mt19937 rng(2012);
  std::uniform_int_distribution<int> byte(0, 255), percent(0, 99), garbage_len(1, 40);
  std::uniform_real_distribution<float> range(0.1f, 8.0f);
  Bytes stream;
  std::vector<Bytes> good;  // telegrams the decoder must give back, in order
  std::size_t corrupted = 0, garbage = 0, acks = 0;
  for (int k = 0; k < 300; ++k) {
    if (percent(rng) < 30) {  // garbage: no STX/ACK/NAK so that the expected counts are exact
      const int n = garbage_len(rng);
      for (int i = 0; i < n; ++i) {
        int b = byte(rng);
        while (b == kStx || b == kAck || b == kNak) b = byte(rng);
        stream.push_back(static_cast<std::uint8_t>(b));
      }
      garbage += static_cast<std::size_t>(n);
    }
    Bytes t;
    if (k % 3 == 0) {
      std::vector<float> r(k % 2 ? 181 : 361);
      for (float& x : r) x = percent(rng) < 5 ? kInf : range(rng);
      t = encodeMeasuredValues(r);
    } else {
      t = encodeModeReply(static_cast<std::uint8_t>(k % 3), static_cast<std::uint8_t>(k));
    }
    const bool corrupt = percent(rng) < 15;
    if (corrupt) {
      std::uniform_int_distribution<std::size_t> where(1, t.size() - 1);  // not the STX
      t[where(rng)] ^= static_cast<std::uint8_t>(1 + byte(rng) % 255);
      ++corrupted;
    } else {
      good.push_back(t);
    }
    stream.insert(stream.end(), t.begin(), t.end());
    if (!corrupt && percent(rng) < 20) {  // an ACK right after a good telegram
      stream.push_back(kAck);
      ++acks;
    }
  }
  // Filler after the last telegram so that no false candidate is left waiting.
  stream.insert(stream.end(), kMaxTelegramSize, 0x00);
  garbage += kMaxTelegramSize;

  TelegramDecoder d;
  std::vector<Bytes> got;
  std::size_t got_acks = 0;
  std::uniform_int_distribution<std::size_t> chunk(1, 97);
  for (std::size_t pos = 0; pos < stream.size();) {
    const std::size_t n = std::min(chunk(rng), stream.size() - pos);
    for (const DecoderEvent& e : d.feed(&stream[pos], n)) {
      if (e.type == DecoderEvent::Type::kTelegram) got.push_back(encodeTelegram(e.telegram));
      if (e.type == DecoderEvent::Type::kAck) ++got_acks;
    }
    pos += n;
  }
  ASSERT_GT(corrupted, 20u);
  EXPECT_EQ(got.size(), good.size());
  EXPECT_TRUE(got == good) << "decoded telegrams differ from the good ones sent";
  EXPECT_EQ(got_acks, acks);
  const DecoderStats& s = d.stats();
  EXPECT_EQ(s.telegrams, good.size());
  // Every damaged telegram is detected once by its own STX (CRC, length or, for a hit on
  // the address byte, address); false candidates inside damaged telegrams may add more.
  EXPECT_GE(s.crc_errors + s.length_errors + s.address_errors, corrupted);
  EXPECT_GE(s.garbage_bytes, garbage);
  EXPECT_EQ(d.buffered(), 0u);
}

TEST(Lms200Dialogue, HostAndEmulatedSensorUnderstandEachOther) {
  // The start-up dialogue of the driver against a minimal sensor emulation built from the
  // sensor-side encoders: every request is ACKed and answered with the reply the telegram
  // listing defines; then the sensor streams 0xB0 telegrams.
  TelegramDecoder sensor_in(kHostAddress), host_in(kSensorAddress);
  Configuration active = Configuration::defaults();
  active.bytes[Configuration::kMeasuringUnits] = Configuration::kUnitsCm;  // factory: cm
  auto sensor = [&](const Bytes& request) {
    Bytes out;
    for (const DecoderEvent& e : sensor_in.feed(request)) {
      const HostRequest r = decodeHostRequest(e.telegram);
      out.push_back(kAck);
      Bytes reply;
      switch (r.kind) {
        case HostRequest::Kind::kModeChange:
          reply = encodeModeReply(r.mode == mode::kInstallation && r.password != "SICK_LMS");
          break;
        case HostRequest::Kind::kSetVariant:
          reply = encodeVariantReply(true, r.angle_deg, r.resolution_centideg);
          break;
        case HostRequest::Kind::kReadConfig:
          reply = encodeReadConfigReply(active);
          break;
        case HostRequest::Kind::kSetConfig:
          active = r.config;
          reply = encodeSetConfigReply(true, active);
          break;
        case HostRequest::Kind::kOther:
          out.back() = kNak;
          break;
      }
      out.insert(out.end(), reply.begin(), reply.end());
    }
    return out;
  };
  auto exchange = [&](const Bytes& request) {
    const auto events = host_in.feed(sensor(request));
    EXPECT_EQ(events.size(), 2u);
    EXPECT_EQ(events.at(0).type, DecoderEvent::Type::kAck);
    return events.at(1).telegram;
  };
  EXPECT_EQ(decodeModeReply(exchange(requestInstallationMode())).result, 0x00);
  EXPECT_EQ(decodeModeReply(exchange(requestInstallationMode("WRONG_PW"))).result, 0x01);
  EXPECT_EQ(decodeModeReply(exchange(requestBaudRate(500000))).result, 0x00);
  const VariantReply v = decodeVariantReply(exchange(requestVariant(180, 50)));
  EXPECT_TRUE(v.accepted);
  const ConfigReply read = decodeConfigReply(exchange(requestReadConfiguration()));
  EXPECT_EQ(read.config.measuringUnits(), Configuration::kUnitsCm);
  const ConfigReply set =
      decodeConfigReply(exchange(requestConfiguration(read.config.forMillimetres8m())));
  EXPECT_TRUE(set.accepted);
  EXPECT_EQ(active.measuringUnits(), Configuration::kUnitsMm);
  EXPECT_EQ(decodeModeReply(exchange(requestContinuousOutput())).result, 0x00);
  // Unknown request -> NAK.
  const auto nak = host_in.feed(sensor(encodeTelegram(kHostAddress, 0x66, {})));
  ASSERT_EQ(nak.size(), 1u);
  EXPECT_EQ(nak[0].type, DecoderEvent::Type::kNak);

  DecodeOptions o;
  o.angle_deg = v.angle_deg;
  o.resolution_centideg = v.resolution_centideg;
  const auto scan = host_in.feed(encodeMeasuredValues(std::vector<float>(361, 4.2f)));
  ASSERT_EQ(scan.size(), 1u);
  const ScanValues s = decodeMeasuredValues(scan[0].telegram, o);
  EXPECT_FLOAT_EQ(s.ranges_m[180], 4.2f);
  EXPECT_EQ(host_in.stats().crc_errors + sensor_in.stats().crc_errors, 0u);
}

TEST(Lms200Decoder, RandomNoiseNeverGrowsTheBuffer) {
  // Pure noise with many STX bytes: nothing valid comes out (a random CRC match needs a
  // plausible address and length and a 1/65536 CRC hit), and the buffer never holds more
  // than one maximum telegram (the bound on latency and memory).
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> byte(0, 255);
  TelegramDecoder d;
  Bytes noise(200000);
  for (auto& b : noise) b = static_cast<std::uint8_t>(byte(rng) < 32 ? kStx : byte(rng));
  std::size_t max_buffered = 0, telegrams = 0;
  for (std::size_t pos = 0; pos < noise.size(); pos += 50) {
    for (const auto& e : d.feed(&noise[pos], 50))
      telegrams += e.type == DecoderEvent::Type::kTelegram;
    max_buffered = std::max(max_buffered, d.buffered());
  }
  EXPECT_LT(max_buffered, kMaxTelegramSize);
  EXPECT_EQ(telegrams, 0u);
  EXPECT_GT(d.stats().garbage_bytes, noise.size() * 9 / 10);
}
