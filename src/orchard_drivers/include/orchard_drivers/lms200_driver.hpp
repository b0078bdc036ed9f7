// The host side of the SICK LMS-200 serial protocol as a state machine, ROS-free and free of
// I/O: it is fed bytes and a monotonic clock and answers with actions (send bytes, change the
// line speed) and decoded scans. The nodelet owns the serial port; tests drive it against
// the emulator without any port.
//
// Start-up dialogue (configure = true), each step with a timeout and retries:
//   1. find the scanner's line speed: at each candidate rate (the target first, then 9600,
//      38400, 19200) ask it to stop continuous output (0x20 0x25) until it answers 0xA0;
//   2. switch to the target rate (0x20 0x40/0x41/0x42/0x48) and follow it;
//   3. installation mode with the password (0x20 0x00 "SICK_LMS");
//   4. read the configuration (0x74), set 8 m range / mm units, write it back (0x77);
//   5. set the angular variant (0x3B: 180 deg, 0.5 or 1 deg);
//   6. request continuous output of all values (0x20 0x24) and stream.
// A step that fails after its retries restarts the dialogue from step 1. With configure =
// false the driver sends nothing and decodes the 0xB0 telegrams a pre-configured scanner
// streams at the given rate.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "orchard_drivers/lms200_protocol.hpp"

namespace orchard_drivers {
namespace lms200 {

struct DriverConfig {
  bool configure = true;
  unsigned baud = 500000;             ///< target rate (configure) or the stream's rate
  unsigned angle_deg = 180;           ///< 180 (or 100)
  unsigned resolution_centideg = 50;  ///< 50 or 100
  std::string password = "SICK_LMS";
  double reply_timeout_s = 0.3;   ///< ACK within 60 ms and the reply soon after (listing)
  double config_timeout_s = 8.0;  ///< writing the configuration takes the scanner seconds
  int retries = 3;
  double restart_backoff_s = 1.0;  ///< pause before the dialogue starts over
};
/// Empty if valid, else what is wrong naming the field and value.
std::string validate(const DriverConfig& c);

struct Action {
  enum class Type { kSend, kSetBaud };
  Type type = Type::kSend;
  Bytes bytes;
  unsigned baud = 0;
};

struct DecodedScan {
  ScanValues values;
  /// Seconds between the first beam and the moment the telegram's last byte arrived:
  /// transmission (8N1: 10 bits per byte at the line rate) plus the mirror's sweep from the
  /// first to the last beam (75 Hz mirror; at 0.5 deg the scan interlaces two turns). The
  /// nodelet stamps the scan with receive time - age.
  double age_s = 0.0;
};

enum class DriverState {
  kDetectingBaud,
  kSwitchingBaud,
  kInstallationMode,
  kReadingConfig,
  kWritingConfig,
  kSettingVariant,
  kStartingStream,
  kStreaming,
  kBackoff,
};
const char* stateName(DriverState s);

struct DriverStats {
  std::uint64_t scans = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t naks = 0;
  std::uint64_t restarts = 0;       ///< dialogue started over
  std::uint64_t bad_telegrams = 0;  ///< CRC-valid telegrams that did not decode (ProtocolError)
  std::uint64_t unexpected = 0;     ///< valid telegrams not expected now
};

class Lms200Driver {
 public:
  explicit Lms200Driver(const DriverConfig& config);

  /// (Re)starts after the port was opened; returns the first actions (line speed, request).
  std::vector<Action> start(double now);
  /// Bytes from the line; scans decoded from them are appended to `scans`.
  std::vector<Action> onBytes(const std::uint8_t* data, std::size_t n, double now,
                              std::vector<DecodedScan>& scans);
  /// Timeouts and retries; call every few tens of milliseconds.
  std::vector<Action> onTick(double now);

  DriverState state() const { return state_; }
  unsigned baud() const { return baud_; }  ///< the rate the host side is set to now
  const DriverStats& stats() const { return stats_; }
  const DecoderStats& decoderStats() const { return decoder_.stats(); }
  const DriverConfig& config() const { return config_; }

 private:
  std::vector<Action> enter(DriverState s, double now);
  std::vector<Action> request(Bytes bytes, double now, double timeout);
  std::vector<Action> retry(double now);
  std::vector<Action> onTelegram(const Telegram& t, double now, std::vector<DecodedScan>& scans);
  void decodeScan(const Telegram& t, std::vector<DecodedScan>& scans);

  DriverConfig config_;
  TelegramDecoder decoder_;
  DriverState state_ = DriverState::kDetectingBaud;
  unsigned baud_ = 9600;
  std::size_t candidate_ = 0;  ///< index into the detection rates
  std::vector<unsigned> candidates_;
  Bytes last_request_;
  double deadline_ = 0.0;
  double timeout_ = 0.3;
  int attempts_ = 0;
  bool acked_ = false;
  Configuration read_config_;
  double last_scan_ = 0.0;
  DriverStats stats_;
};

}  // namespace lms200
}  // namespace orchard_drivers
