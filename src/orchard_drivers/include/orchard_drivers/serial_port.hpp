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
