// SICK LMS-200 serial protocol (RS-232/RS-422), ROS-free.
//
// Telegram (SICK "Telegrams for Configuring and Operating the LMS2xx", telegram listing):
//   STX 0x02 | ADR | LEN (uint16 LE) | CMD | DATA ... | CRC (uint16 LE)
// ADR is 0x00 in host -> sensor telegrams; the sensor answers with 0x80 (its address + 0x80).
// LEN counts CMD + DATA bytes. CRC covers every byte from STX to the last DATA byte and uses
// SICK's CRC-16 (generator 0x8005 in SICK's shift-register form, see crc16()). A telegram is
// at most 812 bytes (the 0xB0 reply with 401 values: 4 + 1 + 2 + 802 + 1 + 2). The sensor
// acknowledges every host telegram with one byte, ACK 0x06 or NAK 0x15, before its reply.
// Every reply of the sensor ends with a status byte (the last DATA byte, counted in LEN).
//
// Everything here is pure byte manipulation: no I/O, no clock, no ROS.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace orchard_drivers {
namespace lms200 {

using Bytes = std::vector<std::uint8_t>;

constexpr std::uint8_t kStx = 0x02;
constexpr std::uint8_t kAck = 0x06;
constexpr std::uint8_t kNak = 0x15;
constexpr std::uint8_t kHostAddress = 0x00;    ///< ADR of host -> sensor telegrams
constexpr std::uint8_t kSensorAddress = 0x80;  ///< ADR of sensor -> host telegrams
constexpr std::size_t kHeaderSize = 4;         ///< STX, ADR, LEN lo, LEN hi
constexpr std::size_t kCrcSize = 2;
constexpr std::size_t kMaxTelegramSize = 812;
constexpr std::size_t kMaxLength = kMaxTelegramSize - kHeaderSize - kCrcSize;  ///< 806 (CMD+DATA)
/// Values of one 0xB0 reply: (806 - CMD - 2 count bytes - status) / 2.
constexpr std::size_t kMaxValues = 401;

/// Command bytes (host requests) and replies (request | 0x80).
namespace cmd {
constexpr std::uint8_t kModeChange = 0x20;  ///< operating mode / baud rate
constexpr std::uint8_t kReadConfig = 0x74;  ///< read the LMS configuration
constexpr std::uint8_t kSetVariant = 0x3B;  ///< angular range and resolution
constexpr std::uint8_t kSetConfig = 0x77;   ///< write the LMS configuration
constexpr std::uint8_t kModeReply = 0xA0;   ///< reply to 0x20
constexpr std::uint8_t kMeasuredValues = 0xB0;
constexpr std::uint8_t kVariantReply = 0xBB;  ///< reply to 0x3B
constexpr std::uint8_t kReadConfigReply = 0xF4;
constexpr std::uint8_t kSetConfigReply = 0xF7;
}  // namespace cmd

/// Mode bytes of request 0x20.
namespace mode {
constexpr std::uint8_t kInstallation = 0x00;    ///< followed by the 8-byte password
constexpr std::uint8_t kContinuousAll = 0x24;   ///< continuous output of all values (0xB0)
constexpr std::uint8_t kStopContinuous = 0x25;  ///< values on request only (ends streaming)
constexpr std::uint8_t kBaud38400 = 0x40;
constexpr std::uint8_t kBaud19200 = 0x41;
constexpr std::uint8_t kBaud9600 = 0x42;
constexpr std::uint8_t kBaud500000 = 0x48;
}  // namespace mode

/// Any malformed telegram content (after the CRC has passed): wrong command, wrong length,
/// value out of its defined range. what() names the telegram, the field and the value.
class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// SICK's CRC-16 of the telegram listing (and sicktoolbox), over `n` bytes:
///   crc = 0; prev = 0; for each byte b: { if (crc & 0x8000) crc = ((crc & 0x7fff) << 1) ^ 0x8005;
///   else crc <<= 1; crc ^= b | (prev << 8); prev = b; }
/// Not the textbook CRC-16/ARC although it uses the same polynomial.
std::uint16_t crc16(const std::uint8_t* data, std::size_t n);
inline std::uint16_t crc16(const Bytes& b) { return crc16(b.data(), b.size()); }

struct Telegram {
  std::uint8_t address = 0;
  std::uint8_t command = 0;
  Bytes data;  ///< DATA bytes after CMD; in sensor replies the last one is the status byte
  bool operator==(const Telegram& o) const {
    return address == o.address && command == o.command && data == o.data;
  }
};

/// Complete telegram bytes, STX .. CRC. Throws std::invalid_argument when 1 + data.size()
/// exceeds kMaxLength.
Bytes encodeTelegram(std::uint8_t address, std::uint8_t command, const Bytes& data);
inline Bytes encodeTelegram(const Telegram& t) {
  return encodeTelegram(t.address, t.command, t.data);
}

// ---------------------------------------------------------------- baud rates
/// Mode byte of request 0x20 for a baud rate (9600, 19200, 38400, 500000), nullopt otherwise.
std::optional<std::uint8_t> baudModeByte(unsigned baud);
/// Inverse of baudModeByte (0 for an unknown byte).
unsigned baudFromModeByte(std::uint8_t mode_byte);

// ---------------------------------------------------------------- configuration (0x74/0x77)
/// The 34-byte LMS2xx configuration block of 0x77 / 0xF4 / 0xF7, byte layout as in the
/// telegram listing and sicktoolbox (sick_lms_2xx_device_config_t):
///  [0-1] blanking (uint16 LE, cm)       [2] stop threshold        [3] peak threshold /
///  sensitivity                          [4] availability (bit 0 highest, bit 1 real-time
///  indices, bit 2 dazzle has no effect) [5] measuring mode        [6] measuring units
///  [7] temporary field  [8] subtractive fields  [9] multiple evaluation  [10] restart
///  [11] restart time    [12] multiple evaluation of suppressed objects
///  [13-17] contour A (reference, +band, -band, start angle, stop angle), [18-22] contour B,
///  [23-27] contour C    [28] pixel-oriented evaluation  [29] single measured value
///  evaluation mode      [30-31] restart times fields B/C (uint16 LE)
///  [32-33] multiple evaluation for dazzle (uint16 LE)
struct Configuration {
  static constexpr std::size_t kSize = 34;
  static constexpr std::size_t kAvailability = 4;
  static constexpr std::size_t kMeasuringMode = 5;
  static constexpr std::size_t kMeasuringUnits = 6;
  static constexpr std::uint8_t kAvailabilityRealTimeIndices = 0x02;
  static constexpr std::uint8_t kMode8mFieldsAbDazzle = 0x00;  ///< 8 m (mm) / 80 m (cm)
  static constexpr std::uint8_t kUnitsCm = 0x00;
  static constexpr std::uint8_t kUnitsMm = 0x01;

  std::array<std::uint8_t, kSize> bytes{};

  /// What the driver sends when it has not read the sensor's own block first. Every byte:
  ///   00 00 | 00 | 00 | 00 | 00 | 01 | 00 | 00 | 02 | 02 | 00 | 00 | 15 x 00 | 00 | 00 |
  ///   00 00 | 00 00
  /// i.e. no blanking, default thresholds, default availability (no real-time indices, so the
  /// 0xB0 layout is count | values | status), measuring mode 0x00 (8 m range in mm with field
  /// A, field B and dazzle flags in bits 13-15), units 0x01 = mm, no temporary or subtractive
  /// fields, multiple evaluation 2, restart 0x02 (no restart block), no contour functions,
  /// no pixel-oriented or single-value evaluation.
  static Configuration defaults();
  /// This block with only what the 8 m / mm operation needs changed: measuring mode 0x00,
  /// units 0x01, the real-time-index availability bit cleared (read-modify-write of 0xF4).
  Configuration forMillimetres8m() const;

  std::uint8_t measuringMode() const { return bytes[kMeasuringMode]; }
  std::uint8_t measuringUnits() const { return bytes[kMeasuringUnits]; }
  bool realTimeIndices() const { return bytes[kAvailability] & kAvailabilityRealTimeIndices; }
  bool operator==(const Configuration& o) const { return bytes == o.bytes; }
};

// ---------------------------------------------------------------- host requests (complete
// telegrams)
/// 0x20 0x00 + 8-byte password (default "SICK_LMS"; exactly 8 characters, else
/// std::invalid_argument).
Bytes requestInstallationMode(const std::string& password = "SICK_LMS");
/// 0x20 with 0x40 (38400), 0x41 (19200), 0x42 (9600) or 0x48 (500000); std::invalid_argument
/// for any other rate.
Bytes requestBaudRate(unsigned baud);
/// 0x3B, angle (deg, 100 or 180) uint16 LE, resolution (1/100 deg: 25, 50, 100) uint16 LE.
/// 0.25 deg only with 100 deg (401 values); other combinations are std::invalid_argument.
Bytes requestVariant(unsigned angle_deg, unsigned resolution_centideg);
/// 0x74 (no data): the sensor answers 0xF4 with its configuration block.
Bytes requestReadConfiguration();
/// 0x77 + the 34 configuration bytes.
Bytes requestConfiguration(const Configuration& config);
/// 0x20 0x24: continuous output of all measured values (0xB0 telegrams).
Bytes requestContinuousOutput();
/// 0x20 0x25: stop continuous output.
Bytes requestStopContinuousOutput();

/// A host request as the sensor (or its emulation) sees it.
struct HostRequest {
  enum class Kind { kModeChange, kSetVariant, kReadConfig, kSetConfig, kOther };
  Kind kind = Kind::kOther;
  std::uint8_t command = 0;
  std::uint8_t mode = 0;   ///< kModeChange: the mode byte
  std::string password;    ///< kModeChange to installation mode
  unsigned angle_deg = 0;  ///< kSetVariant
  unsigned resolution_centideg = 0;
  Configuration config;  ///< kSetConfig
};
/// Interprets a decoded host telegram; ProtocolError on a wrong length.
HostRequest decodeHostRequest(const Telegram& t);

// ---------------------------------------------------------------- sensor replies
struct ModeReply {
  std::uint8_t result = 0;  ///< 0x00 success, 0x01 wrong password, 0x02 error in the LMI
  std::uint8_t status = 0;
};
struct VariantReply {
  bool accepted = false;   ///< byte 0x01 = switched, 0x00 = aborted (angle/resolution kept)
  unsigned angle_deg = 0;  ///< the variant now active
  unsigned resolution_centideg = 0;
  std::uint8_t status = 0;
};
struct ConfigReply {
  bool accepted = false;  ///< 0xF7 only: 0x01 accepted, 0x00 not accepted
  Configuration config;
  std::uint8_t status = 0;
};

/// 0xA0: result | status.
Bytes encodeModeReply(std::uint8_t result, std::uint8_t status = 0);
/// 0xBB: accepted (0x01/0x00) | angle uint16 LE | resolution uint16 LE | status.
Bytes encodeVariantReply(bool accepted, unsigned angle_deg, unsigned resolution_centideg,
                         std::uint8_t status = 0);
/// 0xF4 (reply to 0x74): 34 configuration bytes | status.
Bytes encodeReadConfigReply(const Configuration& config, std::uint8_t status = 0);
/// 0xF7 (reply to 0x77): accepted (0x01/0x00) | the 34 configuration bytes now active | status.
Bytes encodeSetConfigReply(bool accepted, const Configuration& config, std::uint8_t status = 0);

ModeReply decodeModeReply(const Telegram& t);
VariantReply decodeVariantReply(const Telegram& t);
ConfigReply decodeConfigReply(const Telegram& t);  ///< 0xF4 or 0xF7

// ---------------------------------------------------------------- measured values (0xB0)
/// Unit bits 14-15 of the 0xB0 count word.
enum class Unit : std::uint8_t { kCentimetre = 0, kMillimetre = 1 };

/// Width of the range field of one value, set by the measuring mode of the configuration:
/// 8 m/80 m modes 13 bits (flags in bits 13-15), 16 m/160 m 14 bits, 32 m/320 m 15 bits.
enum class RangeBits : std::uint8_t { k13 = 13, k14 = 14, k15 = 15 };

/// Error codes in the range field (telegram listing, "measured value" error messages), as
/// offsets below the field's maximum (2^bits - 1; for 13 bits: 8191):
///   max - 0 (8191) measured value not valid / no object in range -> +Inf (no return, REP-117)
///   max - 1 (8190) dazzling                                       -> NaN
///   max - 2 (8189) operation overflow                             -> NaN
///   max - 4 (8187) signal-to-noise ratio too small                -> NaN
///   max - 5 (8186) error when reading channel 1                   -> NaN
///   max - 8 (8183) measured value > maximum value                 -> +Inf (beyond the range)
///   max - 3, -6, -7 (8188, 8185, 8184): not defined in the listing -> NaN
/// so every raw value >= max - 8 (8183 in 8 m mode) is a code, never a distance.
enum class SpecialCode : std::uint16_t {
  kNotValid = 0,
  kDazzling = 1,
  kOperationOverflow = 2,
  kSignalToNoise = 4,
  kChannel1Error = 5,
  kAboveMaximum = 8,
};
constexpr std::uint16_t kNumSpecialCodes = 9;  ///< codes occupy max-8 .. max

inline std::uint16_t rangeMask(RangeBits b) {
  return static_cast<std::uint16_t>((1u << static_cast<unsigned>(b)) - 1u);
}
/// Raw value of a code for a range field width (e.g. kNotValid, 13 bits -> 8191).
inline std::uint16_t specialRaw(SpecialCode c, RangeBits b = RangeBits::k13) {
  return static_cast<std::uint16_t>(rangeMask(b) - static_cast<std::uint16_t>(c));
}
/// Metres for a raw range field: distance, +Inf or NaN per the table above.
float rawToMetres(std::uint16_t raw_range, Unit unit, RangeBits bits = RangeBits::k13);

struct DecodeOptions {
  RangeBits range_bits = RangeBits::k13;  ///< 8 m mode, what this driver configures
  bool real_time_index = false;           ///< availability bit 1 set: one extra byte after values
  /// Variant configured (angle deg, resolution 1/100 deg); 0 = infer from the value count:
  /// 101 -> 100/1, 181 -> 180/1, 201 -> 100/0.5, 361 -> 180/0.5, 401 -> 100/0.25.
  unsigned angle_deg = 0;
  unsigned resolution_centideg = 0;
};

struct ScanValues {
  std::vector<float> ranges_m;      ///< metres; +Inf no return / beyond range, NaN invalid
  std::vector<std::uint16_t> raw;   ///< range field of each value (flags masked off)
  std::vector<std::uint8_t> flags;  ///< bits above the range field, shifted down (13-bit
                                    ///< mode 0x00: bit 0 field A, bit 1 field B, bit 2 dazzle)
  Unit unit = Unit::kMillimetre;
  /// Count word bits 11-12: index of the partial scan of an interlaced scan; its first beam
  /// is offset by index * 0.25 deg (0 = 0.00, 1 = 0.25, 2 = 0.50, 3 = 0.75 deg), as
  /// sicktoolbox reads it. 0 for ordinary (non-interlaced) scans.
  std::uint8_t partial_scan_index = 0;
  /// Count word bit 13, passed through uninterpreted (set by some firmware in partial scans).
  bool count_bit13 = false;
  std::uint8_t real_time_index = 0;  ///< only with DecodeOptions::real_time_index
  std::uint8_t status = 0;           ///< trailing status byte (bits 0-2: 0 ok ... 4 fatal;
                                     ///< bit 6 implausible values; bit 7 pollution)
  unsigned angle_deg = 0;            ///< angular coverage of the scan (100 or 180)
  unsigned resolution_centideg = 0;  ///< beam spacing in 1/100 deg
  /// First beam in the sensor's frame (x ahead, CCW): -coverage/2 + partial offset, rad.
  double first_angle_rad = 0.0;
  double angle_increment_rad = 0.0;
  std::size_t no_return = 0;  ///< values decoded as +Inf
  std::size_t invalid = 0;    ///< values decoded as NaN
};

/// Decodes a 0xB0 telegram; ProtocolError (naming the field and value) on a wrong command,
/// a length that does not match the count word, reserved unit bits, or a count that does not
/// fit the variant.
ScanValues decodeMeasuredValues(const Telegram& t, const DecodeOptions& options = {});

struct EncodeOptions {
  Unit unit = Unit::kMillimetre;
  RangeBits range_bits = RangeBits::k13;
  std::uint8_t partial_scan_index = 0;  ///< 0..3
  std::uint8_t status = 0;
  /// Code sent for a NaN range (what the sensor would report for an invalid value).
  SpecialCode invalid_code = SpecialCode::kDazzling;
};
/// Raw range field the sensor sends for a range in metres: +Inf -> kNotValid (8191),
/// NaN or negative -> options.invalid_code, finite -> nearest unit (mm or cm), a finite range
/// at or beyond the first code (>= 8183 units in 13-bit mode) -> kAboveMaximum.
std::uint16_t metresToRaw(float range_m, const EncodeOptions& options = {});
/// Sensor side: complete 0xB0 telegram (ADR 0x80) from ranges in metres.
/// std::invalid_argument for more than kMaxValues values or a partial index > 3.
Bytes encodeMeasuredValues(const std::vector<float>& ranges_m, const EncodeOptions& options = {});
/// Same from raw 16-bit values as sent (range field plus any flag bits).
Bytes encodeMeasuredValuesRaw(const std::vector<std::uint16_t>& raw_values,
                              const EncodeOptions& options = {});

// ---------------------------------------------------------------- streaming decoder
struct DecoderEvent {
  enum class Type { kTelegram, kAck, kNak };
  Type type = Type::kTelegram;
  Telegram telegram;  ///< kTelegram only
};

struct DecoderStats {
  std::uint64_t telegrams = 0;  ///< valid telegrams emitted
  std::uint64_t acks = 0;
  std::uint64_t naks = 0;
  std::uint64_t crc_errors = 0;  ///< candidate telegrams (STX, address, length ok) with a bad CRC
  std::uint64_t length_errors = 0;   ///< STX followed by a length of 0 or > kMaxLength
  std::uint64_t address_errors = 0;  ///< STX followed by an unexpected address byte
  std::uint64_t garbage_bytes = 0;   ///< bytes dropped (incl. the STX of rejected candidates)
  std::uint64_t resyncs = 0;         ///< times the decoder lost sync and hunted for STX
};

/// Telegram framer for a byte stream split anywhere. It hunts for STX, checks the address
/// (when one is expected), the length bound (1..806) and the CRC. When a candidate fails,
/// only its STX byte is dropped and the search restarts at the next byte, so telegrams that
/// a false STX (a 0x02 data or noise byte) seemed to swallow are still recovered. A false STX
/// with a plausible length delays output by at most kMaxTelegramSize bytes.
///
/// ACK (0x06) and NAK (0x15) are single bytes between telegrams: they are reported only
/// while the decoder is in sync (at the start, after reset(), after a valid telegram, or
/// after another ACK/NAK). While hunting after garbage or a bad telegram, 0x06/0x15 bytes are
/// counted as garbage: inside a damaged telegram they are far more likely data than
/// acknowledgements. The driver times out and repeats a request whose reply is missing.
class TelegramDecoder {
 public:
  /// `expected_address`: kSensorAddress for the driver, kHostAddress for the sensor
  /// emulation, nullopt to accept any address.
  explicit TelegramDecoder(std::optional<std::uint8_t> expected_address = kSensorAddress);

  std::vector<DecoderEvent> feed(const std::uint8_t* data, std::size_t n);
  std::vector<DecoderEvent> feed(const Bytes& b) { return feed(b.data(), b.size()); }

  /// Drops buffered bytes and returns to the in-sync state (e.g. before sending a request).
  void reset();
  std::size_t buffered() const { return buffer_.size(); }
  const DecoderStats& stats() const { return stats_; }

 private:
  void dropByte(bool lose_sync);
  std::optional<std::uint8_t> expected_address_;
  Bytes buffer_;
  bool in_sync_ = true;
  DecoderStats stats_;
};

}  // namespace lms200
}  // namespace orchard_drivers
