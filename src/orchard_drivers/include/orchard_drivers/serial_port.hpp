// POSIX serial line and pseudo-terminal, ROS-free. The drivers read through SerialPort with
// timeouts and treat a hang-up or I/O error as "device vanished" (reconnect); emulators and
// tests create a PseudoTerminal whose slave side looks like a serial device.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace orchard_drivers {

/// Result of a read: bytes (possibly none on timeout) or the line is gone.
enum class IoStatus { kOk, kTimeout, kClosed, kError };

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// Opens `path` raw 8N1 without flow control at `baud` (9600, 19200, 38400, 57600,
  /// 115200, 230400, 460800, 500000). Returns false with error() set on failure.
  bool open(const std::string& path, int baud);
  void close();
  bool isOpen() const { return fd_ >= 0; }
  /// Changes the line speed (e.g. after the LMS-200 baud switch).
  bool setBaud(int baud);
  /// Waits up to timeout_ms for data and appends what is there (at most max bytes).
  IoStatus read(std::vector<std::uint8_t>& out, int timeout_ms, std::size_t max = 4096);
  /// Writes everything within timeout_ms.
  IoStatus write(const std::uint8_t* data, std::size_t n, int timeout_ms);
  IoStatus write(const std::vector<std::uint8_t>& data, int timeout_ms) {
    return write(data.data(), data.size(), timeout_ms);
  }
  IoStatus write(const std::string& data, int timeout_ms) {
    return write(reinterpret_cast<const std::uint8_t*>(data.data()), data.size(), timeout_ms);
  }
  /// Discards unread input.
  void flushInput();
  const std::string& error() const { return error_; }
  const std::string& path() const { return path_; }

  /// True when `baud` is one of the supported rates.
  static bool supportedBaud(int baud);

 private:
  int fd_ = -1;
  std::string path_;
  std::string error_;
};

/// A serial device that may vanish and come back (USB adapters): poll() opens it when it
/// is closed, at most once per reconnect period, reads when it is open and closes it when
/// the line is gone. The drivers' I/O threads are a loop over poll().
class ReconnectingPort {
 public:
  enum class Event { kWaiting, kOpened, kData, kTimeout, kLost };

  ReconnectingPort(std::string path, int baud, double reconnect_period_s)
      : path_(std::move(path)), baud_(baud), period_(reconnect_period_s) {}

  /// `now`: a monotonic clock in seconds. kOpened: just (re)opened (reconnects() counts all
  /// but the first); kData: bytes appended to `out`; kLost: the device vanished (closed);
  /// kWaiting: closed and not yet time to retry (returns after a short sleep).
  Event poll(std::vector<std::uint8_t>& out, int timeout_ms, double now);

  SerialPort& port() { return port_; }
  bool isOpen() const { return port_.isOpen(); }
  const std::string& path() const { return path_; }
  /// Why the device is not open (empty while open).
  const std::string& problem() const { return problem_; }
  std::uint64_t reconnects() const { return reconnects_; }

 private:
  SerialPort port_;
  std::string path_;
  int baud_;
  double period_;
  double last_try_ = -1e300;
  bool opened_once_ = false;
  std::uint64_t reconnects_ = 0;
  std::string problem_ = "not opened yet";
};

/// A pseudo-terminal pair: the master is ours, the slave path is what a driver opens.
/// Optionally a stable symlink points at the slave (like a udev name), so a test can
/// "unplug" (close) and "replug" (new pty, same link) the device.
class PseudoTerminal {
 public:
  PseudoTerminal() = default;
  ~PseudoTerminal();
  PseudoTerminal(const PseudoTerminal&) = delete;
  PseudoTerminal& operator=(const PseudoTerminal&) = delete;

  /// Creates the pair (raw mode) and, if link is not empty, (re)points `link` at the slave.
  bool open(const std::string& link = "");
  /// Closes the master: the slave side sees a hang-up. The link is left dangling (an
  /// unplugged device); the destructor removes it.
  void close();
  bool isOpen() const { return master_ >= 0; }
  const std::string& slavePath() const { return slave_; }
  /// The line speed the other side set with tcsetattr (ptys share their termios), 0 if
  /// unknown. An emulated device compares it with its own rate: at the wrong rate a real
  /// UART reads noise.
  int lineBaud() const;
  const std::string& error() const { return error_; }

  IoStatus read(std::vector<std::uint8_t>& out, int timeout_ms, std::size_t max = 4096);
  IoStatus write(const std::uint8_t* data, std::size_t n, int timeout_ms);
  IoStatus write(const std::vector<std::uint8_t>& data, int timeout_ms) {
    return write(data.data(), data.size(), timeout_ms);
  }
  IoStatus write(const std::string& data, int timeout_ms) {
    return write(reinterpret_cast<const std::uint8_t*>(data.data()), data.size(), timeout_ms);
  }

 private:
  int master_ = -1;
  int slave_keepalive_ = -1;  ///< keeps the slave open so writes do not fail before a reader
  std::string slave_;
  std::string link_;  ///< removed when this object goes (a stale link must not outlive us)
  std::string error_;
};

}  // namespace orchard_drivers
