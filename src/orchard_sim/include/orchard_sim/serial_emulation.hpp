// Serial emulation of the simulated instruments, ROS-free: the SICK LMS-200 (the scanner's
// side of the telegram protocol, streaming 0xB0 telegrams once the driver asks for them) and
// the RTK-GNSS receiver (NMEA 0183 GGA, RMC, GST, VTG at the fix rate) on pseudo-terminals,
// so the real drivers run in the loop instead of the simulator publishing /scan and /gps/fix.
#pragma once

#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "orchard_drivers/lms200_emulator.hpp"
#include "orchard_drivers/serial_port.hpp"
#include "orchard_map/geodesy.hpp"
#include "orchard_sim/sensors.hpp"

namespace orchard_sim {

/// NMEA sentences (with CR LF) a receiver would send for one fix: GGA, RMC, GST, VTG.
/// `utc_epoch` is the UNIX time of simulation time 0; course and speed from the truth.
std::string nmeaSentences(const GpsFixData& fix, const TractorState& truth,
                          const orchard_map::UtmDatum& datum, double geoid_separation,
                          double utc_epoch);

class SerialEmulation {
 public:
  /// Empty link names switch that instrument off. Throws std::runtime_error naming the link
  /// when a pseudo-terminal cannot be created.
  SerialEmulation(const std::string& lms200_link, const std::string& gnss_link,
                  const orchard_drivers::lms200::Lms200Emulator::Options& lms200);

  bool lms200() const { return lms_pty_ != nullptr; }
  bool gnss() const { return gnss_pty_ != nullptr; }
  /// Answers what the driver sent to the scanner (start-up dialogue); call often.
  void poll();
  /// Streams one scan (only once the driver requested continuous output). As the real
  /// scanner, it sends the telegram once the mirror has swept the scan and the bytes have
  /// crossed the line: at scan.stamp + sweep + transmission, released by advance().
  void onScan(const LaserScanData& scan);
  /// Writes what is due at simulation time t; call every step.
  void advance(double t);
  /// Writes the sentences of one fix.
  void onFix(const GpsFixData& fix, const TractorState& truth, const orchard_map::UtmDatum& datum,
             double geoid_separation, double utc_epoch);

  const orchard_drivers::lms200::Lms200Emulator& scanner() const { return scanner_; }
  std::uint64_t scansWritten() const { return scans_written_; }
  std::uint64_t fixesWritten() const { return fixes_written_; }
  std::uint64_t writeErrors() const { return write_errors_; }

 private:
  std::unique_ptr<orchard_drivers::PseudoTerminal> lms_pty_, gnss_pty_;
  orchard_drivers::lms200::Lms200Emulator scanner_;
  std::deque<std::pair<double, std::vector<std::uint8_t>>> pending_;  ///< (due time, telegram)
  std::uint64_t scans_written_ = 0, fixes_written_ = 0, write_errors_ = 0;
};

}  // namespace orchard_sim
