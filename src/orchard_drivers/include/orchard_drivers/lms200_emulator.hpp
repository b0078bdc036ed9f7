// The scanner's side of the SICK LMS-200 serial protocol, ROS-free: answers the start-up
// dialogue (installation mode with password, baud switch, variant, configuration read and
// write, continuous output) with ACK and the reply telegrams, and encodes the 0xB0
// measured values it streams. Used by the simulator's serial emulation and by the driver
// tests on a pseudo-terminal.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "orchard_drivers/lms200_protocol.hpp"

namespace orchard_drivers {
namespace lms200 {

class Lms200Emulator {
 public:
  struct Options {
    unsigned baud = 9600;    ///< the LMS-200 powers up at 9600 baud
    bool streaming = false;  ///< a pre-configured scanner streams from power-up
    unsigned angle_deg = 180;
    unsigned resolution_centideg = 100;
    Configuration config = Configuration::defaults();  ///< its configuration block (cm)
    std::string password = "SICK_LMS";
  };

  Lms200Emulator();
  explicit Lms200Emulator(const Options& options);

  /// Bytes from the host; returns what the scanner sends back (ACK + reply telegram per
  /// request, NAK for a request it cannot parse). A baud switch takes effect after its reply.
  Bytes onHostBytes(const std::uint8_t* data, std::size_t n);
  Bytes onHostBytes(const Bytes& b) { return onHostBytes(b.data(), b.size()); }

  /// The 0xB0 telegram for one scan while streaming (nullopt otherwise). `ranges_m` are
  /// resampled to the active variant when their count differs (nearest beam).
  std::optional<Bytes> scanTelegram(const std::vector<float>& ranges_m) const;

  bool streaming() const { return streaming_; }
  bool installationMode() const { return installation_; }
  unsigned baud() const { return baud_; }
  unsigned angleDeg() const { return angle_; }
  unsigned resolutionCentideg() const { return resolution_; }
  Unit unit() const;
  std::size_t beams() const { return angle_ * 100 / resolution_ + 1; }
  std::uint64_t requests() const { return requests_; }
  std::uint64_t naks() const { return naks_; }

 private:
  Bytes reply(const Telegram& t);

  Options options_;
  TelegramDecoder decoder_;
  unsigned baud_;
  bool streaming_;
  bool installation_ = false;
  unsigned angle_, resolution_;
  Configuration config_;
  std::uint64_t requests_ = 0, naks_ = 0;
};

}  // namespace lms200
}  // namespace orchard_drivers
