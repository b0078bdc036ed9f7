// A SICK LMS-200 on a pseudo-terminal, for bench tests of the driver without hardware: the
// scanner's side of the start-up dialogue (lms200::Lms200Emulator), then 0xB0 telegrams at
// 37.5 Hz of a known pattern, with optional garbage bytes, corrupted CRCs and an unplug.
//   lms200_emulator_pty --link PATH [--duration S] [--garbage-every N] [--corrupt-every N]
//                       [--unplug-at S --unplug-for S] [--streaming]
// Range of beam i of scan k: 1.0 + 0.01 * ((i + k) % 500) m; beam 7 never returns (+Inf).
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <thread>

#include "orchard_drivers/lms200_emulator.hpp"
#include "orchard_drivers/serial_port.hpp"

using namespace orchard_drivers;

int main(int argc, char** argv) {
  std::string link;
  double duration = 60.0, unplug_at = -1.0, unplug_for = 2.0;
  long garbage_every = 0, corrupt_every = 0;
  bool streaming = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.find(":=") != std::string::npos) continue;  // roslaunch's __name:=, __log:=
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "lms200_emulator_pty: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--link")
      link = value();
    else if (a == "--duration")
      duration = std::stod(value());
    else if (a == "--garbage-every")
      garbage_every = std::stol(value());
    else if (a == "--corrupt-every")
      corrupt_every = std::stol(value());
    else if (a == "--unplug-at")
      unplug_at = std::stod(value());
    else if (a == "--unplug-for")
      unplug_for = std::stod(value());
    else if (a == "--streaming")
      streaming = true;
    else {
      std::cerr << "lms200_emulator_pty: unknown argument '" << a << "'\n";
      return 2;
    }
  }
  if (link.empty()) {
    std::cerr << "usage: lms200_emulator_pty --link PATH [options]\n";
    return 2;
  }
  lms200::Lms200Emulator::Options options;
  if (streaming) {
    options.streaming = true;
    options.baud = 500000;
    options.resolution_centideg = 50;
    options.config = lms200::Configuration::defaults().forMillimetres8m();
  }
  auto scanner = std::make_unique<lms200::Lms200Emulator>(options);
  PseudoTerminal pty;
  if (!pty.open(link)) {
    std::cerr << "lms200_emulator_pty: " << pty.error() << "\n";
    return 1;
  }
  std::mt19937 rng(11);
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  bool unplugged = false;
  long k = 0;
  double next_scan = 0.0;
  while (elapsed() < duration) {
    const double t = elapsed();
    if (!unplugged && unplug_at >= 0.0 && t >= unplug_at && t < unplug_at + unplug_for) {
      pty.close();  // unplug: the driver's reads fail
      unplugged = true;
      std::cerr << "lms200_emulator_pty: unplugged at " << t << " s\n";
    }
    if (unplugged && t >= unplug_at + unplug_for) {
      scanner = std::make_unique<lms200::Lms200Emulator>(lms200::Lms200Emulator::Options{});
      if (!pty.open(link)) return 1;  // replug: a power-cycled scanner at 9600 baud
      unplugged = false;
      unplug_at = -1.0;
      std::cerr << "lms200_emulator_pty: replugged at " << t << " s\n";
    }
    if (unplugged) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    std::vector<std::uint8_t> in;
    while (pty.read(in, 2) == IoStatus::kOk) {
    }
    // At a rate other than the scanner's, the host's bytes are noise and so are ours.
    const int line = pty.lineBaud();
    const bool same_rate = line == 0 || static_cast<unsigned>(line) == scanner->baud();
    if (!in.empty() && same_rate) {
      const auto reply = scanner->onHostBytes(in);
      if (!reply.empty()) pty.write(reply, 100);
    }
    if (t >= next_scan) {
      next_scan += 1.0 / 37.5;
      std::vector<float> ranges(scanner->beams());
      for (std::size_t i = 0; i < ranges.size(); ++i) {
        ranges[i] = 1.0f + 0.01f * static_cast<float>((i + static_cast<std::size_t>(k)) % 500);
      }
      ranges[7] = std::numeric_limits<float>::infinity();
      if (auto tel = scanner->scanTelegram(ranges)) {
        ++k;
        if (corrupt_every > 0 && k % corrupt_every == 0) (*tel)[tel->size() / 2] ^= 0x10;
        if (!same_rate) {
          for (auto& b : *tel) b = static_cast<std::uint8_t>(rng());
        }
        pty.write(*tel, 100);
        if (garbage_every > 0 && k % garbage_every == 0) {
          std::vector<std::uint8_t> junk(37);
          for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
          pty.write(junk, 100);
        }
      }
    }
  }
  return 0;
}
