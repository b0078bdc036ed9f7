#include "orchard_drivers/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

namespace orchard_drivers {

namespace {

speed_t speedOf(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    default:
      return 0;
  }
}

std::string errnoText(const std::string& what) { return what + ": " + std::strerror(errno); }

bool makeRaw(int fd, speed_t speed, std::string& error) {
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) {
    error = errnoText("tcgetattr");
    return false;
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB | PARENB);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (speed != 0) {
    cfsetispeed(&tio, speed);
    cfsetospeed(&tio, speed);
  }
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    error = errnoText("tcsetattr");
    return false;
  }
  return true;
}

IoStatus readFd(int fd, std::vector<std::uint8_t>& out, int timeout_ms, std::size_t max,
                std::string& error) {
  if (fd < 0) return IoStatus::kClosed;
  pollfd p{fd, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  if (r < 0) {
    if (errno == EINTR) return IoStatus::kTimeout;
    error = errnoText("poll");
    return IoStatus::kError;
  }
  if (r == 0) return IoStatus::kTimeout;
  if (p.revents & POLLIN) {
    std::uint8_t buf[4096];
    const ssize_t n = ::read(fd, buf, std::min(max, sizeof(buf)));
    if (n > 0) {
      out.insert(out.end(), buf, buf + n);
      return IoStatus::kOk;
    }
    if (n == 0) return IoStatus::kClosed;
    if (errno == EAGAIN || errno == EINTR) return IoStatus::kTimeout;
    error = errnoText("read");
    return errno == EIO ? IoStatus::kClosed : IoStatus::kError;
  }
  if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) return IoStatus::kClosed;
  return IoStatus::kTimeout;
}

IoStatus writeFd(int fd, const std::uint8_t* data, std::size_t n, int timeout_ms,
                 std::string& error) {
  if (fd < 0) return IoStatus::kClosed;
  std::size_t done = 0;
  while (done < n) {
    pollfd p{fd, POLLOUT, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    if (r == 0) return IoStatus::kTimeout;
    if (r < 0) {
      if (errno == EINTR) continue;
      error = errnoText("poll");
      return IoStatus::kError;
    }
    if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) return IoStatus::kClosed;
    const ssize_t w = ::write(fd, data + done, n - done);
    if (w < 0) {
      if (errno == EAGAIN || errno == EINTR) continue;
      error = errnoText("write");
      return errno == EIO ? IoStatus::kClosed : IoStatus::kError;
    }
    done += static_cast<std::size_t>(w);
  }
  return IoStatus::kOk;
}

}  // namespace

SerialPort::~SerialPort() { close(); }

bool SerialPort::supportedBaud(int baud) { return speedOf(baud) != 0; }

bool SerialPort::open(const std::string& path, int baud) {
  close();
  path_ = path;
  if (!supportedBaud(baud)) {
    error_ = "unsupported baud rate " + std::to_string(baud);
    return false;
  }
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    error_ = errnoText("open " + path);
    return false;
  }
  if (!makeRaw(fd_, speedOf(baud), error_)) {
    close();
    return false;
  }
  error_.clear();
  return true;
}

void SerialPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool SerialPort::setBaud(int baud) {
  if (fd_ < 0 || !supportedBaud(baud)) return false;
  tcdrain(fd_);
  return makeRaw(fd_, speedOf(baud), error_);
}

IoStatus SerialPort::read(std::vector<std::uint8_t>& out, int timeout_ms, std::size_t max) {
  return readFd(fd_, out, timeout_ms, max, error_);
}

IoStatus SerialPort::write(const std::uint8_t* data, std::size_t n, int timeout_ms) {
  return writeFd(fd_, data, n, timeout_ms, error_);
}

void SerialPort::flushInput() {
  if (fd_ >= 0) tcflush(fd_, TCIFLUSH);
}

ReconnectingPort::Event ReconnectingPort::poll(std::vector<std::uint8_t>& out, int timeout_ms,
                                               double now) {
  if (!port_.isOpen()) {
    if (now - last_try_ < period_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(std::min(timeout_ms, 50)));
      return Event::kWaiting;
    }
    last_try_ = now;
    if (!port_.open(path_, baud_)) {
      problem_ = port_.error();
      return Event::kWaiting;
    }
    problem_.clear();
    if (opened_once_) ++reconnects_;
    opened_once_ = true;
    return Event::kOpened;
  }
  const std::size_t before = out.size();
  switch (port_.read(out, timeout_ms)) {
    case IoStatus::kOk:
      return out.size() > before ? Event::kData : Event::kTimeout;
    case IoStatus::kTimeout:
      return Event::kTimeout;
    case IoStatus::kClosed:
    case IoStatus::kError:
      break;
  }
  problem_ = "device vanished: " + port_.error();
  port_.close();
  return Event::kLost;
}

PseudoTerminal::~PseudoTerminal() {
  close();
  if (!link_.empty()) ::unlink(link_.c_str());
}

bool PseudoTerminal::open(const std::string& link) {
  close();
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) {
    error_ = errnoText("posix_openpt");
    close();
    return false;
  }
  char name[128];
  if (ptsname_r(master_, name, sizeof(name)) != 0) {
    error_ = errnoText("ptsname");
    close();
    return false;
  }
  slave_ = name;
  slave_keepalive_ = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (slave_keepalive_ < 0 || !makeRaw(slave_keepalive_, 0, error_) ||
      !makeRaw(master_, 0, error_)) {
    if (error_.empty()) error_ = errnoText("open " + slave_);
    close();
    return false;
  }
  if (!link.empty()) {
    const std::string tmp = link + ".tmp";
    ::unlink(tmp.c_str());
    if (::symlink(name, tmp.c_str()) != 0 || ::rename(tmp.c_str(), link.c_str()) != 0) {
      error_ = errnoText("symlink " + link);
      close();
      return false;
    }
    link_ = link;
  }
  return true;
}

int PseudoTerminal::lineBaud() const {
  if (master_ < 0) return 0;
  termios tio{};
  if (tcgetattr(master_, &tio) != 0) return 0;
  const speed_t s = cfgetospeed(&tio);
  for (int b : {9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000}) {
    if (speedOf(b) == s) return b;
  }
  return 0;
}

void PseudoTerminal::close() {
  if (slave_keepalive_ >= 0) ::close(slave_keepalive_);
  if (master_ >= 0) ::close(master_);
  slave_keepalive_ = master_ = -1;
}

IoStatus PseudoTerminal::read(std::vector<std::uint8_t>& out, int timeout_ms, std::size_t max) {
  return readFd(master_, out, timeout_ms, max, error_);
}

IoStatus PseudoTerminal::write(const std::uint8_t* data, std::size_t n, int timeout_ms) {
  return writeFd(master_, data, n, timeout_ms, error_);
}

}  // namespace orchard_drivers
