#include <gtest/gtest.h>
#include <unistd.h>

#include <memory>
#include <string>

#include "orchard_drivers/serial_port.hpp"

using orchard_drivers::IoStatus;
using orchard_drivers::PseudoTerminal;
using orchard_drivers::SerialPort;

namespace {
std::string tempLink(const char* name) {
  return std::string("/tmp/orchard_test_") + name + "_" + std::to_string(::getpid());
}
}  // namespace

TEST(SerialPort, RoundTripThroughAPseudoTerminal) {
  PseudoTerminal pty;
  const std::string link = tempLink("roundtrip");
  ASSERT_TRUE(pty.open(link)) << pty.error();
  SerialPort port;
  ASSERT_TRUE(port.open(link, 500000)) << port.error();
  ASSERT_EQ(pty.write(std::string("$GPGGA,hello\r\n"), 100), IoStatus::kOk);
  std::vector<std::uint8_t> got;
  while (got.size() < 14 && port.read(got, 200) == IoStatus::kOk) {
  }
  EXPECT_EQ(std::string(got.begin(), got.end()), "$GPGGA,hello\r\n");
  ASSERT_EQ(port.write(std::vector<std::uint8_t>{0x02, 0x00, 0x02}, 100), IoStatus::kOk);
  got.clear();
  while (got.size() < 3 && pty.read(got, 200) == IoStatus::kOk) {
  }
  EXPECT_EQ(got, (std::vector<std::uint8_t>{0x02, 0x00, 0x02}));  // raw: no byte mangled
  ::unlink(link.c_str());
}

TEST(PseudoTerminal, SeesTheLineSpeedTheDriverSets) {
  PseudoTerminal pty;
  ASSERT_TRUE(pty.open());
  SerialPort port;
  ASSERT_TRUE(port.open(pty.slavePath(), 9600));
  EXPECT_EQ(pty.lineBaud(), 9600);
  ASSERT_TRUE(port.setBaud(500000));
  EXPECT_EQ(pty.lineBaud(), 500000);
}

TEST(SerialPort, TimeoutWhenSilent) {
  PseudoTerminal pty;
  ASSERT_TRUE(pty.open());
  SerialPort port;
  ASSERT_TRUE(port.open(pty.slavePath(), 9600));
  std::vector<std::uint8_t> got;
  EXPECT_EQ(port.read(got, 50), IoStatus::kTimeout);
  EXPECT_TRUE(got.empty());
}

TEST(SerialPort, UnplugIsSeenAndReplugWorksThroughTheSameName) {
  const std::string link = tempLink("replug");
  auto pty = std::make_unique<PseudoTerminal>();
  ASSERT_TRUE(pty->open(link));
  SerialPort port;
  ASSERT_TRUE(port.open(link, 115200));
  pty.reset();  // unplug: the master side goes away
  std::vector<std::uint8_t> got;
  IoStatus s = IoStatus::kTimeout;
  for (int i = 0; i < 10 && s == IoStatus::kTimeout; ++i) s = port.read(got, 50);
  EXPECT_TRUE(s == IoStatus::kClosed || s == IoStatus::kError);
  port.close();
  EXPECT_FALSE(SerialPort().open(link, 115200));  // dangling name: not there
  PseudoTerminal again;                           // replug
  ASSERT_TRUE(again.open(link));
  ASSERT_TRUE(port.open(link, 115200)) << port.error();
  ASSERT_EQ(again.write(std::string("x"), 100), IoStatus::kOk);
  got.clear();
  EXPECT_EQ(port.read(got, 500), IoStatus::kOk);
  ::unlink(link.c_str());
}

TEST(SerialPort, RejectsUnsupportedBaudAndMissingDevice) {
  SerialPort port;
  EXPECT_FALSE(port.open("/dev/null", 12345));
  EXPECT_NE(port.error().find("12345"), std::string::npos);
  EXPECT_FALSE(port.open("/nonexistent/ttyUSB9", 9600));
  EXPECT_NE(port.error().find("/nonexistent/ttyUSB9"), std::string::npos);
}

TEST(ReconnectingPort, WaitsOpensReadsLosesAndReconnects) {
  const std::string link = tempLink("reconnecting");
  ::unlink(link.c_str());
  orchard_drivers::ReconnectingPort rp(link, 115200, 1.0);
  using E = orchard_drivers::ReconnectingPort::Event;
  std::vector<std::uint8_t> buf;
  double now = 100.0;
  EXPECT_EQ(rp.poll(buf, 10, now), E::kWaiting);  // no device yet
  EXPECT_FALSE(rp.problem().empty());
  auto pty = std::make_unique<PseudoTerminal>();
  ASSERT_TRUE(pty->open(link));
  EXPECT_EQ(rp.poll(buf, 10, now + 0.5), E::kWaiting);  // not yet time to retry
  EXPECT_EQ(rp.poll(buf, 10, now + 1.1), E::kOpened);
  EXPECT_EQ(rp.reconnects(), 0u);
  ASSERT_EQ(pty->write(std::string("abc"), 100), IoStatus::kOk);
  EXPECT_EQ(rp.poll(buf, 200, now + 1.2), E::kData);
  EXPECT_EQ(std::string(buf.begin(), buf.end()), "abc");
  pty.reset();  // unplug
  E e = E::kTimeout;
  for (int i = 0; i < 10 && e == E::kTimeout; ++i) e = rp.poll(buf, 20, now + 1.3);
  EXPECT_EQ(e, E::kLost);
  PseudoTerminal again;
  ASSERT_TRUE(again.open(link));
  EXPECT_EQ(rp.poll(buf, 10, now + 2.5), E::kOpened);
  EXPECT_EQ(rp.reconnects(), 1u);
}
