// libFuzzer target: the scanner side of the LMS-200 protocol (Lms200Emulator::onHostBytes) on
// arbitrary host bytes.
//
// Input layout: byte 0 selects the emulator's power-up options (streaming, variant), bytes
// 1..2 are chunk sizes (1..256, used in turn), the rest is what the host sends.
// Oracles (any failure aborts, i.e. is a finding):
//  - what the scanner sends back is a clean stream: a host-side decoder sees no garbage and no
//    bad telegram, one ACK or NAK per host telegram (in order, at once), ACK exactly for the
//    requests decodeHostRequest understands, after every ACK the reply telegram of that
//    request (command | 0x80), and every reply decodes with its decoder (decodeModeReply,
//    decodeVariantReply, decodeConfigReply) without any exception (a malformed reply of the
//    sensor itself is a bug) and says what the request asked for (password check, variant
//    accepted iff the sensor has it, configuration written as sent);
//  - the state stays valid: a variant the sensor has, a baud rate it has;
//  - while streaming, scanTelegram gives a 0xB0 telegram that decodeMeasuredValues accepts
//    for the active variant, with beams() values.
// ASan/UBSan/LeakSanitizer report memory errors, undefined behaviour and leaks.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <limits>
#include <optional>
#include <tuple>
#include <vector>

#include "crc_repair.hpp"
#include "orchard_drivers/lms200_emulator.hpp"

using namespace orchard_drivers::lms200;

namespace {

#define FUZZ_CHECK(cond)                                                                           \
  do {                                                                                             \
    if (!(cond)) {                                                                                 \
      std::fprintf(stderr, "fuzz_lms200_emulator: check failed: %s (line %d)\n", #cond, __LINE__); \
      std::abort();                                                                                \
    }                                                                                              \
  } while (0)

constexpr std::size_t kHeader = 3;

bool validVariant(unsigned angle, unsigned res) {
  return (angle == 180 && (res == 100 || res == 50)) ||
         (angle == 100 && (res == 100 || res == 50 || res == 25));
}

/// A scan of 181 beams with every kind of value: in range, beyond the range, no return,
/// invalid, negative.
std::vector<float> scan() {
  std::vector<float> r(181);
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < r.size(); ++i) {
    switch (i % 6) {
      case 0:
        r[i] = 0.01f * static_cast<float>(i);
        break;
      case 1:
        r[i] = 100.0f;
        break;
      case 2:
        r[i] = inf;
        break;
      case 3:
        r[i] = nan;
        break;
      case 4:
        r[i] = -1.0f;
        break;
      default:
        r[i] = 7.5f;
    }
  }
  return r;
}

/// Checks one answer of the scanner to the host telegrams `pending` (decoded from the host's
/// bytes by a decoder of its own, in order); returns the number of ACK + NAK bytes in it.
std::size_t checkAnswer(TelegramDecoder& host, const Bytes& answer, std::deque<Telegram>& pending) {
  std::size_t acknowledgements = 0;
  std::optional<HostRequest> awaiting;  // ACKed request whose reply comes next
  for (const DecoderEvent& e : host.feed(answer)) {
    if (e.type == DecoderEvent::Type::kTelegram) {
      FUZZ_CHECK(awaiting.has_value());
      const HostRequest req = *awaiting;
      awaiting.reset();
      const Telegram& t = e.telegram;
      FUZZ_CHECK(t.address == kSensorAddress);
      FUZZ_CHECK(t.command == (req.command | 0x80u));  // the reply to this request
      switch (t.command) {
        case cmd::kModeReply: {
          const ModeReply r = decodeModeReply(t);
          FUZZ_CHECK(r.result <= 0x02);
          if (req.mode == mode::kInstallation)
            FUZZ_CHECK((r.result == 0x00) == (req.password == "SICK_LMS"));
          break;
        }
        case cmd::kVariantReply: {
          const VariantReply v = decodeVariantReply(t);
          FUZZ_CHECK(validVariant(v.angle_deg, v.resolution_centideg));
          FUZZ_CHECK(v.accepted == validVariant(req.angle_deg, req.resolution_centideg));
          if (v.accepted)
            FUZZ_CHECK(v.angle_deg == req.angle_deg &&
                       v.resolution_centideg == req.resolution_centideg);
          break;
        }
        case cmd::kReadConfigReply:
          FUZZ_CHECK(decodeConfigReply(t).accepted);
          break;
        case cmd::kSetConfigReply: {
          const ConfigReply r = decodeConfigReply(t);
          if (r.accepted) FUZZ_CHECK(r.config == req.config);
          break;
        }
        default:
          FUZZ_CHECK(!"a reply telegram with an unknown command");
      }
    } else {
      FUZZ_CHECK(!awaiting);  // an ACK is followed by its reply before the next byte
      FUZZ_CHECK(!pending.empty());
      const Telegram request = pending.front();
      pending.pop_front();
      ++acknowledgements;
      // ACK exactly for the requests the sensor understands, NAK for the others.
      std::optional<HostRequest> req;
      try {
        req = decodeHostRequest(request);
      } catch (const ProtocolError&) {
      }
      const bool understood = req && req->kind != HostRequest::Kind::kOther;
      FUZZ_CHECK(understood == (e.type == DecoderEvent::Type::kAck));
      if (understood) awaiting = req;
    }
  }
  FUZZ_CHECK(!awaiting);
  FUZZ_CHECK(pending.empty());  // every complete request is answered at once
  FUZZ_CHECK(host.buffered() == 0);
  const DecoderStats& s = host.stats();
  FUZZ_CHECK(s.garbage_bytes == 0 && s.crc_errors == 0 && s.length_errors == 0 &&
             s.address_errors == 0);
  return acknowledgements;
}

void checkState(const Lms200Emulator& emu) {
  FUZZ_CHECK(validVariant(emu.angleDeg(), emu.resolutionCentideg()));
  FUZZ_CHECK(baudModeByte(emu.baud()).has_value());
  FUZZ_CHECK(emu.beams() == emu.angleDeg() * 100 / emu.resolutionCentideg() + 1);
  FUZZ_CHECK(emu.naks() <= emu.requests());
}

void checkScan(const Lms200Emulator& emu, const std::vector<float>& ranges) {
  const auto t = emu.scanTelegram(ranges);
  FUZZ_CHECK(t.has_value() == emu.streaming());
  if (!t) return;
  TelegramDecoder host(kSensorAddress);
  const auto ev = host.feed(*t);
  FUZZ_CHECK(ev.size() == 1 && ev[0].type == DecoderEvent::Type::kTelegram);
  DecodeOptions o;
  o.angle_deg = emu.angleDeg();
  o.resolution_centideg = emu.resolutionCentideg();
  const ScanValues s = decodeMeasuredValues(ev[0].telegram, o);
  FUZZ_CHECK(s.ranges_m.size() == emu.beams());
  FUZZ_CHECK(s.unit == emu.unit());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < kHeader) return 0;
  static const std::vector<float> kScan = scan();
  static const unsigned kVariants[5][2] = {{180, 100}, {180, 50}, {100, 100}, {100, 50}, {100, 25}};
  Lms200Emulator::Options options;
  options.streaming = data[0] & 0x1u;
  options.angle_deg = kVariants[(data[0] >> 1) % 5][0];
  options.resolution_centideg = kVariants[(data[0] >> 1) % 5][1];
  Lms200Emulator emu(options);
  TelegramDecoder host(kSensorAddress);
  TelegramDecoder mirror(kHostAddress);  // what the emulator's own framer should see
  std::deque<Telegram> pending;

  const std::uint8_t* stream = data + kHeader;
  const std::size_t n = size - kHeader;
  std::size_t pos = 0, k = 0, acknowledgements = 0;
  checkScan(emu, kScan);
  // The scan is checked again whenever what shapes it (streaming, variant, unit) changes.
  auto shape = [&emu] {
    return std::make_tuple(emu.streaming(), emu.angleDeg(), emu.resolutionCentideg(), emu.unit());
  };
  auto checked = shape();
  while (pos < n) {
    const std::size_t len = std::min<std::size_t>(n - pos, data[1 + k++ % 2] + 1u);
    for (const DecoderEvent& e : mirror.feed(stream + pos, len))
      if (e.type == DecoderEvent::Type::kTelegram) pending.push_back(e.telegram);
    acknowledgements += checkAnswer(host, emu.onHostBytes(stream + pos, len), pending);
    pos += len;
    checkState(emu);
    if (shape() != checked) {
      checkScan(emu, kScan);
      checked = shape();
    }
  }
  FUZZ_CHECK(acknowledgements == emu.requests());
  return 0;
}

// Custom mutator: libFuzzer's own mutations, then (every other time) the CRC of each
// plausible telegram in the stream recomputed, so that mutated telegram contents get past
// the framer's CRC check and reach the decoders.
extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);
extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size,
                                               std::size_t max_size, unsigned int seed) {
  size = LLVMFuzzerMutate(data, size, max_size);
  if ((seed & 1u) == 0 || size <= kHeader) return size;
  repairLms200Crcs(data, size, kHeader);
  return size;
}
