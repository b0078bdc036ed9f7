// libFuzzer target: the LMS-200 telegram framer and the reply decoders on arbitrary bytes.
//
// Input layout: byte 0 selects the decoder's expected address and the decode options,
// bytes 1..4 are the chunk sizes (1..256, used in turn), the rest is the serial byte stream.
// Oracles (any failure aborts, i.e. is a finding):
//  - the stream fed in chunks gives exactly the events and statistics of the stream fed at
//    once (the framer is documented for "a byte stream split anywhere");
//  - at most one incomplete telegram stays buffered (< kMaxTelegramSize bytes);
//  - every decoded telegram re-encodes to a telegram that decodes to itself;
//  - decodeMeasuredValues / decodeModeReply / decodeVariantReply / decodeConfigReply /
//    decodeHostRequest either return a consistent value or throw ProtocolError (the only
//    documented exception; anything else escapes to libFuzzer and is reported); all of them
//    run on the first telegram of an input, the one(s) of its command on the others.
// ASan/UBSan/LeakSanitizer report memory errors, undefined behaviour and leaks.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <vector>

#include "crc_repair.hpp"
#include "orchard_drivers/lms200_protocol.hpp"

using namespace orchard_drivers::lms200;

namespace {

#define FUZZ_CHECK(cond)                                                                  \
  do {                                                                                    \
    if (!(cond)) {                                                                        \
      std::fprintf(stderr, "fuzz_lms200: check failed: %s (line %d)\n", #cond, __LINE__); \
      std::abort();                                                                       \
    }                                                                                     \
  } while (0)

constexpr std::size_t kHeader = 5;  // options byte + 4 chunk sizes

bool sameEvents(const std::vector<DecoderEvent>& a, const std::vector<DecoderEvent>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].type != b[i].type) return false;
    if (a[i].type == DecoderEvent::Type::kTelegram && !(a[i].telegram == b[i].telegram))
      return false;
  }
  return true;
}

bool sameStats(const DecoderStats& a, const DecoderStats& b) {
  return a.telegrams == b.telegrams && a.acks == b.acks && a.naks == b.naks &&
         a.crc_errors == b.crc_errors && a.length_errors == b.length_errors &&
         a.address_errors == b.address_errors && a.garbage_bytes == b.garbage_bytes &&
         a.resyncs == b.resyncs;
}

void checkScan(const ScanValues& s, const Telegram& t, const DecodeOptions& o) {
  const std::size_t n = s.ranges_m.size();
  FUZZ_CHECK(s.raw.size() == n && s.flags.size() == n);
  FUZZ_CHECK(t.data.size() == 2 + 2 * n + (o.real_time_index ? 1u : 0u) + 1);
  FUZZ_CHECK(s.resolution_centideg > 0);
  FUZZ_CHECK(s.angle_deg * 100 == (n - 1) * s.resolution_centideg);
  FUZZ_CHECK(s.partial_scan_index <= 3);
  FUZZ_CHECK(s.no_return + s.invalid <= n);
  FUZZ_CHECK(std::isfinite(s.first_angle_rad) && std::isfinite(s.angle_increment_rad));
  const std::uint16_t mask = rangeMask(o.range_bits);
  const float max_m = (s.unit == Unit::kMillimetre ? 0.001f : 0.01f) * mask;
  EncodeOptions eo;
  eo.unit = s.unit;
  eo.range_bits = o.range_bits;
  eo.partial_scan_index = s.partial_scan_index;
  eo.status = s.status;
  std::size_t inf = 0, nan = 0;
  for (std::size_t i = 0; i < n; ++i) {
    FUZZ_CHECK(s.raw[i] <= mask);
    FUZZ_CHECK(s.flags[i] < (1u << (16 - static_cast<unsigned>(o.range_bits))));
    const float r = s.ranges_m[i];
    if (std::isnan(r)) {
      ++nan;
    } else if (std::isinf(r)) {
      FUZZ_CHECK(r > 0);
      ++inf;
    } else {
      FUZZ_CHECK(r >= 0.0f && r <= max_m);
      // A distance converts back to the raw value it was decoded from.
      FUZZ_CHECK(metresToRaw(r, eo) == s.raw[i]);
    }
  }
  FUZZ_CHECK(inf == s.no_return && nan == s.invalid);
  FUZZ_CHECK(s.status == t.data.back());
  // Decoded values re-encode to the same telegram (the encoder has no real-time index and
  // never sets count word bits 10 and 13, which the decoder ignores or passes through).
  const unsigned count_word = t.data[0] | (t.data[1] << 8);
  if (!o.real_time_index && (count_word & 0x2400u) == 0) {
    std::vector<std::uint16_t> values(n);
    for (std::size_t i = 0; i < n; ++i)
      values[i] = static_cast<std::uint16_t>(s.raw[i] |
                                             (s.flags[i] << static_cast<unsigned>(o.range_bits)));
    FUZZ_CHECK(encodeMeasuredValuesRaw(values, eo) ==
               encodeTelegram(kSensorAddress, t.command, t.data));
  }
}

/// Runs the decoders on one telegram: the decoder of its command, or (`every_decoder`, the
/// first telegram of an input) all of them, which also covers the wrong-command rejections.
/// Only the matching decoders run on the other telegrams: a ProtocolError costs microseconds
/// (unwinding, message), and inputs hold dozens of telegrams.
void decodeAll(const Telegram& t, const DecodeOptions& o, bool every_decoder) {
  // Framing round trip: a decoded telegram re-encodes and decodes to itself.
  const Bytes again = encodeTelegram(t);
  TelegramDecoder d(std::nullopt);
  const auto ev = d.feed(again);
  FUZZ_CHECK(ev.size() == 1 && ev[0].type == DecoderEvent::Type::kTelegram);
  FUZZ_CHECK(ev[0].telegram == t);
  FUZZ_CHECK(d.buffered() == 0);

  const std::uint8_t c = t.command;
  if (every_decoder || c == cmd::kMeasuredValues) {
    try {
      checkScan(decodeMeasuredValues(t, o), t, o);
    } catch (const ProtocolError&) {
    }
    try {
      checkScan(decodeMeasuredValues(t), t, DecodeOptions{});
    } catch (const ProtocolError&) {
    }
  }
  if (every_decoder || c == cmd::kModeReply) {
    try {
      const ModeReply r = decodeModeReply(t);
      FUZZ_CHECK(r.status == t.data.back());
    } catch (const ProtocolError&) {
    }
  }
  if (every_decoder || c == cmd::kVariantReply) {
    try {
      const VariantReply r = decodeVariantReply(t);
      FUZZ_CHECK(r.status == t.data.back() && r.angle_deg <= 0xFFFF);
    } catch (const ProtocolError&) {
    }
  }
  if (every_decoder || c == cmd::kReadConfigReply || c == cmd::kSetConfigReply) {
    try {
      const ConfigReply r = decodeConfigReply(t);
      FUZZ_CHECK(r.status == t.data.back());
      FUZZ_CHECK(c == cmd::kReadConfigReply || c == cmd::kSetConfigReply);
    } catch (const ProtocolError&) {
    }
  }
  try {
    const HostRequest r = decodeHostRequest(t);
    if (r.kind == HostRequest::Kind::kModeChange && r.mode == mode::kInstallation)
      FUZZ_CHECK(r.password.size() == 8);
  } catch (const ProtocolError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < kHeader) return 0;
  const std::uint8_t sel = data[0];
  std::optional<std::uint8_t> address;
  switch (sel & 0x3u) {
    case 0:
      address = kSensorAddress;
      break;
    case 1:
      address = kHostAddress;
      break;
    default:
      address = std::nullopt;
  }
  DecodeOptions o;
  static const RangeBits kBits[] = {RangeBits::k13, RangeBits::k14, RangeBits::k15, RangeBits::k13};
  o.range_bits = kBits[(sel >> 2) & 0x3u];
  o.real_time_index = (sel >> 4) & 0x1u;
  // Variants: inferred (0/0), the five valid ones, and two the sensor does not have.
  static const unsigned kVariants[8][2] = {{0, 0},    {180, 100}, {180, 50}, {100, 100},
                                           {100, 50}, {100, 25},  {90, 100}, {100, 0}};
  o.angle_deg = kVariants[sel >> 5][0];
  o.resolution_centideg = kVariants[sel >> 5][1];
  const std::uint8_t* chunks = data + 1;
  const std::uint8_t* stream = data + kHeader;
  const std::size_t n = size - kHeader;

  TelegramDecoder whole(address), split(address);
  const std::vector<DecoderEvent> all = whole.feed(stream, n);
  FUZZ_CHECK(whole.buffered() < kMaxTelegramSize);

  std::vector<DecoderEvent> pieces;
  std::size_t pos = 0, k = 0;
  while (pos < n) {
    const std::size_t len = std::min<std::size_t>(n - pos, chunks[k++ % 4] + 1u);
    std::vector<DecoderEvent> ev = split.feed(stream + pos, len);
    FUZZ_CHECK(split.buffered() < kMaxTelegramSize);
    pieces.insert(pieces.end(), ev.begin(), ev.end());
    pos += len;
  }
  FUZZ_CHECK(sameEvents(all, pieces));
  FUZZ_CHECK(sameStats(whole.stats(), split.stats()));
  FUZZ_CHECK(whole.buffered() == split.buffered());

  std::size_t telegrams = 0, telegram_bytes = 0;
  for (const DecoderEvent& e : all) {
    if (e.type != DecoderEvent::Type::kTelegram) continue;
    ++telegrams;
    telegram_bytes += kHeaderSize + 1 + e.telegram.data.size() + kCrcSize;
    FUZZ_CHECK(!address || e.telegram.address == *address);
    FUZZ_CHECK(e.telegram.data.size() + 1 <= kMaxLength);
    decodeAll(e.telegram, o, telegrams == 1);
  }
  const DecoderStats& st = whole.stats();
  FUZZ_CHECK(telegrams == st.telegrams);
  // Every input byte is accounted for: telegrams, ACK/NAK, garbage, or still buffered.
  FUZZ_CHECK(telegram_bytes + st.acks + st.naks + st.garbage_bytes + whole.buffered() == n);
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
