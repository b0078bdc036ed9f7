#include "orchard_drivers/lms200_protocol.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace orchard_drivers {
namespace lms200 {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kDegToRad = M_PI / 180.0;

std::string hex(unsigned v) {
  std::ostringstream s;
  s << "0x" << std::hex << std::uppercase << v;
  return s.str();
}

void put16(Bytes& b, unsigned v) {
  b.push_back(static_cast<std::uint8_t>(v & 0xFFu));
  b.push_back(static_cast<std::uint8_t>((v >> 8) & 0xFFu));
}

unsigned get16(const Bytes& b, std::size_t i) {
  return static_cast<unsigned>(b[i]) | (static_cast<unsigned>(b[i + 1]) << 8);
}

std::string name(std::uint8_t command) { return "LMS-200 telegram " + hex(command); }

void expectCommand(const Telegram& t, std::uint8_t command) {
  if (t.command != command)
    throw ProtocolError(name(t.command) + ": field command: value " + hex(t.command) +
                        ": expected " + hex(command));
}

void expectSize(const Telegram& t, std::size_t size, const char* layout) {
  if (t.data.size() != size)
    throw ProtocolError(name(t.command) + ": field length: value " +
                        std::to_string(t.data.size() + 1) + ": expected " +
                        std::to_string(size + 1) + " (" + layout + ")");
}

bool validVariant(unsigned angle, unsigned res) {
  if (angle == 180) return res == 100 || res == 50;
  if (angle == 100) return res == 100 || res == 50 || res == 25;
  return false;
}

}  // namespace

std::uint16_t crc16(const std::uint8_t* data, std::size_t n) {
  constexpr std::uint16_t kGeneratorPolynomial = 0x8005;
  std::uint16_t crc = 0;
  std::uint8_t prev = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (crc & 0x8000u) {
      crc = static_cast<std::uint16_t>(((crc & 0x7FFFu) << 1) ^ kGeneratorPolynomial);
    } else {
      crc = static_cast<std::uint16_t>(crc << 1);
    }
    crc ^= static_cast<std::uint16_t>(data[i] | (prev << 8));
    prev = data[i];
  }
  return crc;
}

Bytes encodeTelegram(std::uint8_t address, std::uint8_t command, const Bytes& data) {
  const std::size_t length = 1 + data.size();
  if (length > kMaxLength)
    throw std::invalid_argument(name(command) + ": length " + std::to_string(length) +
                                " exceeds the maximum " + std::to_string(kMaxLength));
  Bytes out;
  out.reserve(kHeaderSize + length + kCrcSize);
  out.push_back(kStx);
  out.push_back(address);
  put16(out, static_cast<unsigned>(length));
  out.push_back(command);
  out.insert(out.end(), data.begin(), data.end());
  put16(out, crc16(out));
  return out;
}

// ---------------------------------------------------------------- baud rates

std::optional<std::uint8_t> baudModeByte(unsigned baud) {
  switch (baud) {
    case 9600:
      return mode::kBaud9600;
    case 19200:
      return mode::kBaud19200;
    case 38400:
      return mode::kBaud38400;
    case 500000:
      return mode::kBaud500000;
    default:
      return std::nullopt;
  }
}

unsigned baudFromModeByte(std::uint8_t mode_byte) {
  switch (mode_byte) {
    case mode::kBaud9600:
      return 9600;
    case mode::kBaud19200:
      return 19200;
    case mode::kBaud38400:
      return 38400;
    case mode::kBaud500000:
      return 500000;
    default:
      return 0;
  }
}

// ---------------------------------------------------------------- configuration

Configuration Configuration::defaults() {
  Configuration c;  // all zero, then the non-zero bytes
  c.bytes[kMeasuringMode] = kMode8mFieldsAbDazzle;
  c.bytes[kMeasuringUnits] = kUnitsMm;
  c.bytes[9] = 0x02;   // multiple evaluation: 2 scans
  c.bytes[10] = 0x02;  // restart: no restart block
  return c;
}

Configuration Configuration::forMillimetres8m() const {
  Configuration c = *this;
  c.bytes[kMeasuringMode] = kMode8mFieldsAbDazzle;
  c.bytes[kMeasuringUnits] = kUnitsMm;
  c.bytes[kAvailability] =
      static_cast<std::uint8_t>(c.bytes[kAvailability] & ~kAvailabilityRealTimeIndices);
  return c;
}

// ---------------------------------------------------------------- host requests

Bytes requestInstallationMode(const std::string& password) {
  if (password.size() != 8)
    throw std::invalid_argument("LMS-200 installation mode: password must have 8 characters, got " +
                                std::to_string(password.size()));
  Bytes data(1 + password.size(), mode::kInstallation);
  std::copy(password.begin(), password.end(), data.begin() + 1);
  return encodeTelegram(kHostAddress, cmd::kModeChange, data);
}

Bytes requestBaudRate(unsigned baud) {
  const auto byte = baudModeByte(baud);
  if (!byte)
    throw std::invalid_argument("LMS-200 baud rate " + std::to_string(baud) +
                                " not supported (9600, 19200, 38400, 500000)");
  return encodeTelegram(kHostAddress, cmd::kModeChange, {*byte});
}

Bytes requestVariant(unsigned angle_deg, unsigned resolution_centideg) {
  if (!validVariant(angle_deg, resolution_centideg))
    throw std::invalid_argument(
        "LMS-200 variant " + std::to_string(angle_deg) + " deg / " +
        std::to_string(resolution_centideg) +
        "/100 deg not supported (180/100, 180/50, 100/100, 100/50, 100/25)");
  Bytes data;
  put16(data, angle_deg);
  put16(data, resolution_centideg);
  return encodeTelegram(kHostAddress, cmd::kSetVariant, data);
}

Bytes requestReadConfiguration() { return encodeTelegram(kHostAddress, cmd::kReadConfig, {}); }

Bytes requestConfiguration(const Configuration& config) {
  return encodeTelegram(kHostAddress, cmd::kSetConfig,
                        Bytes(config.bytes.begin(), config.bytes.end()));
}

Bytes requestContinuousOutput() {
  return encodeTelegram(kHostAddress, cmd::kModeChange, {mode::kContinuousAll});
}

Bytes requestStopContinuousOutput() {
  return encodeTelegram(kHostAddress, cmd::kModeChange, {mode::kStopContinuous});
}

HostRequest decodeHostRequest(const Telegram& t) {
  HostRequest r;
  r.command = t.command;
  switch (t.command) {
    case cmd::kModeChange:
      if (t.data.empty()) expectSize(t, 1, "mode byte");
      r.kind = HostRequest::Kind::kModeChange;
      r.mode = t.data[0];
      if (r.mode == mode::kInstallation) {
        expectSize(t, 9, "mode 0x00 + 8-byte password");
        r.password.assign(t.data.begin() + 1, t.data.end());
      }
      break;
    case cmd::kSetVariant:
      expectSize(t, 4, "angle uint16 + resolution uint16");
      r.kind = HostRequest::Kind::kSetVariant;
      r.angle_deg = get16(t.data, 0);
      r.resolution_centideg = get16(t.data, 2);
      break;
    case cmd::kReadConfig:
      expectSize(t, 0, "no data");
      r.kind = HostRequest::Kind::kReadConfig;
      break;
    case cmd::kSetConfig:
      expectSize(t, Configuration::kSize, "34 configuration bytes");
      r.kind = HostRequest::Kind::kSetConfig;
      std::copy(t.data.begin(), t.data.end(), r.config.bytes.begin());
      break;
    default:
      r.kind = HostRequest::Kind::kOther;
  }
  return r;
}

// ---------------------------------------------------------------- sensor replies

Bytes encodeModeReply(std::uint8_t result, std::uint8_t status) {
  return encodeTelegram(kSensorAddress, cmd::kModeReply, {result, status});
}

Bytes encodeVariantReply(bool accepted, unsigned angle_deg, unsigned resolution_centideg,
                         std::uint8_t status) {
  Bytes data{static_cast<std::uint8_t>(accepted ? 0x01 : 0x00)};
  put16(data, angle_deg);
  put16(data, resolution_centideg);
  data.push_back(status);
  return encodeTelegram(kSensorAddress, cmd::kVariantReply, data);
}

Bytes encodeReadConfigReply(const Configuration& config, std::uint8_t status) {
  Bytes data(config.bytes.begin(), config.bytes.end());
  data.push_back(status);
  return encodeTelegram(kSensorAddress, cmd::kReadConfigReply, data);
}

Bytes encodeSetConfigReply(bool accepted, const Configuration& config, std::uint8_t status) {
  Bytes data{static_cast<std::uint8_t>(accepted ? 0x01 : 0x00)};
  data.insert(data.end(), config.bytes.begin(), config.bytes.end());
  data.push_back(status);
  return encodeTelegram(kSensorAddress, cmd::kSetConfigReply, data);
}

ModeReply decodeModeReply(const Telegram& t) {
  expectCommand(t, cmd::kModeReply);
  expectSize(t, 2, "result + status");
  return {t.data[0], t.data[1]};
}

VariantReply decodeVariantReply(const Telegram& t) {
  expectCommand(t, cmd::kVariantReply);
  expectSize(t, 6, "accepted + angle uint16 + resolution uint16 + status");
  VariantReply r;
  r.accepted = t.data[0] == 0x01;
  r.angle_deg = get16(t.data, 1);
  r.resolution_centideg = get16(t.data, 3);
  r.status = t.data[5];
  return r;
}

ConfigReply decodeConfigReply(const Telegram& t) {
  ConfigReply r;
  std::size_t offset = 0;
  if (t.command == cmd::kReadConfigReply) {
    expectSize(t, Configuration::kSize + 1, "34 configuration bytes + status");
    r.accepted = true;
  } else {
    expectCommand(t, cmd::kSetConfigReply);
    expectSize(t, Configuration::kSize + 2, "accepted + 34 configuration bytes + status");
    r.accepted = t.data[0] == 0x01;
    offset = 1;
  }
  std::copy(t.data.begin() + static_cast<std::ptrdiff_t>(offset),
            t.data.begin() + static_cast<std::ptrdiff_t>(offset + Configuration::kSize),
            r.config.bytes.begin());
  r.status = t.data.back();
  return r;
}

// ---------------------------------------------------------------- measured values

float rawToMetres(std::uint16_t raw_range, Unit unit, RangeBits bits) {
  const std::uint16_t max = rangeMask(bits);
  const std::uint16_t value = static_cast<std::uint16_t>(raw_range & max);
  if (value + kNumSpecialCodes > max) {  // value >= max - 8: an error code
    const auto code = static_cast<SpecialCode>(max - value);
    if (code == SpecialCode::kNotValid || code == SpecialCode::kAboveMaximum) return kInf;
    return kNaN;
  }
  const float scale = unit == Unit::kMillimetre ? 0.001f : 0.01f;
  return static_cast<float>(value) * scale;
}

ScanValues decodeMeasuredValues(const Telegram& t, const DecodeOptions& options) {
  expectCommand(t, cmd::kMeasuredValues);
  const std::string where = name(t.command);
  if (t.data.size() < 3)
    throw ProtocolError(where + ": field length: value " + std::to_string(t.data.size() + 1) +
                        ": shorter than command + count word + status");
  ScanValues s;
  const unsigned count_word = get16(t.data, 0);
  const std::size_t n = count_word & 0x3FFu;
  s.partial_scan_index = static_cast<std::uint8_t>((count_word >> 11) & 0x3u);
  s.count_bit13 = (count_word >> 13) & 0x1u;
  const unsigned unit_bits = (count_word >> 14) & 0x3u;
  if (unit_bits > 1)
    throw ProtocolError(where + ": field count word unit bits 14-15: value " +
                        std::to_string(unit_bits) + ": reserved (0 = cm, 1 = mm)");
  s.unit = static_cast<Unit>(unit_bits);
  const std::size_t expected = 2 + 2 * n + (options.real_time_index ? 1 : 0) + 1;
  if (t.data.size() != expected)
    throw ProtocolError(where + ": field length: value " + std::to_string(t.data.size() + 1) +
                        ": count word says " + std::to_string(n) + " values, so expected " +
                        std::to_string(expected + 1));

  // Variant: configured, or inferred from the count.
  unsigned angle = options.angle_deg, res = options.resolution_centideg;
  if (angle == 0 || res == 0) {
    switch (n) {
      case 101:
        angle = 100, res = 100;
        break;
      case 181:
        angle = 180, res = 100;
        break;
      case 201:
        angle = 100, res = 50;
        break;
      case 361:
        angle = 180, res = 50;
        break;
      case 401:
        angle = 100, res = 25;
        break;
      default:
        throw ProtocolError(where + ": field count word number of values: value " +
                            std::to_string(n) +
                            ": matches no variant (101, 181, 201, 361 or 401 values)");
    }
  } else if (n == 0 || angle * 100 != (n - 1) * res) {
    throw ProtocolError(where + ": field count word number of values: value " + std::to_string(n) +
                        ": the configured variant " + std::to_string(angle) + " deg / " +
                        std::to_string(res) + "/100 deg has " +
                        std::to_string(angle * 100 / res + 1));
  }
  s.angle_deg = angle;
  s.resolution_centideg = res;
  s.angle_increment_rad = res / 100.0 * kDegToRad;
  s.first_angle_rad = (-0.5 * angle + 0.25 * s.partial_scan_index) * kDegToRad;

  const std::uint16_t mask = rangeMask(options.range_bits);
  const unsigned shift = static_cast<unsigned>(options.range_bits);
  s.ranges_m.resize(n);
  s.raw.resize(n);
  s.flags.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned v = get16(t.data, 2 + 2 * i);
    s.raw[i] = static_cast<std::uint16_t>(v & mask);
    s.flags[i] = static_cast<std::uint8_t>(v >> shift);
    s.ranges_m[i] = rawToMetres(s.raw[i], s.unit, options.range_bits);
    if (std::isnan(s.ranges_m[i])) {
      ++s.invalid;
    } else if (std::isinf(s.ranges_m[i])) {
      ++s.no_return;
    }
  }
  if (options.real_time_index) s.real_time_index = t.data[2 + 2 * n];
  s.status = t.data.back();
  return s;
}

std::uint16_t metresToRaw(float range_m, const EncodeOptions& options) {
  const std::uint16_t max = rangeMask(options.range_bits);
  if (std::isinf(range_m) && range_m > 0)
    return specialRaw(SpecialCode::kNotValid, options.range_bits);
  if (std::isnan(range_m) || range_m < 0.0f)
    return specialRaw(options.invalid_code, options.range_bits);
  const double units = range_m / (options.unit == Unit::kMillimetre ? 0.001 : 0.01);
  const double first_code = static_cast<double>(max - (kNumSpecialCodes - 1));
  if (units + 0.5 >= first_code) return specialRaw(SpecialCode::kAboveMaximum, options.range_bits);
  return static_cast<std::uint16_t>(std::lround(units));
}

Bytes encodeMeasuredValuesRaw(const std::vector<std::uint16_t>& raw_values,
                              const EncodeOptions& options) {
  if (raw_values.size() > kMaxValues)
    throw std::invalid_argument("LMS-200 0xB0: " + std::to_string(raw_values.size()) +
                                " values exceed the maximum " + std::to_string(kMaxValues));
  if (options.partial_scan_index > 3)
    throw std::invalid_argument("LMS-200 0xB0: partial scan index " +
                                std::to_string(options.partial_scan_index) + " > 3");
  const unsigned count_word = static_cast<unsigned>(raw_values.size()) |
                              (static_cast<unsigned>(options.partial_scan_index) << 11) |
                              (static_cast<unsigned>(options.unit) << 14);
  Bytes data;
  data.reserve(3 + 2 * raw_values.size());
  put16(data, count_word);
  for (std::uint16_t v : raw_values) put16(data, v);
  data.push_back(options.status);
  return encodeTelegram(kSensorAddress, cmd::kMeasuredValues, data);
}

Bytes encodeMeasuredValues(const std::vector<float>& ranges_m, const EncodeOptions& options) {
  std::vector<std::uint16_t> raw(ranges_m.size());
  for (std::size_t i = 0; i < ranges_m.size(); ++i) raw[i] = metresToRaw(ranges_m[i], options);
  return encodeMeasuredValuesRaw(raw, options);
}

// ---------------------------------------------------------------- streaming decoder

TelegramDecoder::TelegramDecoder(std::optional<std::uint8_t> expected_address)
    : expected_address_(expected_address) {}

void TelegramDecoder::reset() {
  buffer_.clear();
  in_sync_ = true;
}

void TelegramDecoder::dropByte(bool lose_sync) {
  // The caller advances past the dropped byte.
  ++stats_.garbage_bytes;
  if (lose_sync && in_sync_) {
    in_sync_ = false;
    ++stats_.resyncs;
  }
}

std::vector<DecoderEvent> TelegramDecoder::feed(const std::uint8_t* data, std::size_t n) {
  std::vector<DecoderEvent> events;
  buffer_.insert(buffer_.end(), data, data + n);
  std::size_t pos = 0;  // first unconsumed byte
  while (pos < buffer_.size()) {
    const std::uint8_t b = buffer_[pos];
    if (b != kStx) {
      if (in_sync_ && (b == kAck || b == kNak)) {
        DecoderEvent e;
        e.type = b == kAck ? DecoderEvent::Type::kAck : DecoderEvent::Type::kNak;
        ++(b == kAck ? stats_.acks : stats_.naks);
        events.push_back(std::move(e));
      } else {
        dropByte(true);
      }
      ++pos;
      continue;
    }
    const std::size_t avail = buffer_.size() - pos;
    if (avail < 2) break;
    if (expected_address_ && buffer_[pos + 1] != *expected_address_) {
      ++stats_.address_errors;
      dropByte(true);
      ++pos;
      continue;
    }
    if (avail < kHeaderSize) break;
    const std::size_t length = get16(buffer_, pos + 2);
    if (length == 0 || length > kMaxLength) {
      ++stats_.length_errors;
      dropByte(true);
      ++pos;
      continue;
    }
    const std::size_t total = kHeaderSize + length + kCrcSize;
    if (avail < total) break;
    const std::uint16_t crc = crc16(&buffer_[pos], kHeaderSize + length);
    if (crc != get16(buffer_, pos + kHeaderSize + length)) {
      ++stats_.crc_errors;
      dropByte(true);
      ++pos;
      continue;
    }
    DecoderEvent e;
    e.type = DecoderEvent::Type::kTelegram;
    e.telegram.address = buffer_[pos + 1];
    e.telegram.command = buffer_[pos + kHeaderSize];
    e.telegram.data.assign(
        buffer_.begin() + static_cast<std::ptrdiff_t>(pos + kHeaderSize + 1),
        buffer_.begin() + static_cast<std::ptrdiff_t>(pos + kHeaderSize + length));
    events.push_back(std::move(e));
    ++stats_.telegrams;
    in_sync_ = true;
    pos += total;
  }
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(pos));
  return events;
}

}  // namespace lms200
}  // namespace orchard_drivers
