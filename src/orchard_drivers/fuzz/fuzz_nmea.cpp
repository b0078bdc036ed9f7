// libFuzzer target: the NMEA line splitter, parseLine and Parser on arbitrary bytes.
//
// Input layout: bytes 0..1 are chunk sizes (1..256, used in turn), the rest is the byte stream
// of the receiver. Oracles (any failure aborts, i.e. is a finding):
//  - the stream split into chunks gives the same lines and statistics as the stream at once;
//  - every line is non-empty, at most kMaxLineLength long, has no CR/LF or other control
//    character, and has a '$' only in front (comment lines excepted);
//  - parseLine never throws (documented), Parser's counters add up to the lines it saw, a
//    kSentence result carries the sentence of its type, an error result carries a message;
//  - a parsed sentence written back with the writer parses again as the same sentence with
//    the same values, within the writer's decimals.
// ASan/UBSan/LeakSanitizer report memory errors, undefined behaviour and leaks.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "orchard_drivers/nmea.hpp"

using namespace orchard_drivers::nmea;

namespace {

#define FUZZ_CHECK(cond)                                                                \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::fprintf(stderr, "fuzz_nmea: check failed: %s (line %d)\n", #cond, __LINE__); \
      std::abort();                                                                     \
    }                                                                                   \
  } while (0)

constexpr std::size_t kHeader = 2;

bool sameStats(const SplitterStats& a, const SplitterStats& b) {
  return a.lines == b.lines && a.overlong_lines == b.overlong_lines &&
         a.garbage_bytes == b.garbage_bytes;
}

void checkLine(const std::string& l) {
  FUZZ_CHECK(!l.empty() && l.size() <= kMaxLineLength);
  for (std::size_t i = 0; i < l.size(); ++i) {
    const auto c = static_cast<unsigned char>(l[i]);
    FUZZ_CHECK(c >= 0x20 && c != 0x7F);
    if (l[0] != '#' && i > 0) FUZZ_CHECK(c != '$');
  }
}

/// The writer's text for a parsed sentence.
std::string write(const Sentence& s) {
  if (const auto* g = std::get_if<Gga>(&s)) return writeGga(*g);
  if (const auto* r = std::get_if<Rmc>(&s)) return writeRmc(*r);
  if (const auto* g = std::get_if<Gst>(&s)) return writeGst(*g);
  if (const auto* v = std::get_if<Vtg>(&s)) return writeVtg(*v);
  return writeHdt(std::get<Hdt>(s));
}

/// `a` written with `decimals` decimals and read back gives `b`: both NaN (an empty field), or
/// within half a unit of the last written digit (plus double rounding at large magnitudes).
bool near(double a, double b, int decimals) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::fabs(a - b) <= 0.5 * std::pow(10.0, -decimals) * 1.000001 + 1e-15 * std::fabs(a);
}

/// Seconds of the day written with 2 decimals: equal modulo a day (a leap second 60.xx wraps).
bool nearTime(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  const double d = std::fmod(std::fabs(a - b), 86400.0);
  return std::min(d, 86400.0 - d) <= 0.005 * 1.000001;
}

#define NEAR(field, decimals) near(a.field, b.field, decimals)

/// The values survive write + parse within the writer's decimals (lat/lon: 1e-7 minute).
bool sameValues(const Sentence& x, const Sentence& y) {
  if (const auto* pa = std::get_if<Gga>(&x)) {
    const Gga &a = *pa, &b = std::get<Gga>(y);
    return a.talker == b.talker && nearTime(a.utc_time_s, b.utc_time_s) &&
           near(a.latitude_deg, b.latitude_deg, 8) && near(a.longitude_deg, b.longitude_deg, 8) &&
           a.quality == b.quality && a.satellites == b.satellites && NEAR(hdop, 2) &&
           NEAR(altitude_msl_m, 3) && NEAR(geoid_separation_m, 3) && NEAR(dgps_age_s, 1) &&
           a.dgps_station == b.dgps_station;
  }
  if (const auto* pa = std::get_if<Rmc>(&x)) {
    const Rmc &a = *pa, &b = std::get<Rmc>(y);
    return a.talker == b.talker && nearTime(a.utc_time_s, b.utc_time_s) && a.valid == b.valid &&
           near(a.latitude_deg, b.latitude_deg, 8) && near(a.longitude_deg, b.longitude_deg, 8) &&
           near(a.speed_mps / kKnotToMps, b.speed_mps / kKnotToMps, 3) && NEAR(course_deg, 2) &&
           a.day == b.day && a.month == b.month && a.year == b.year &&
           NEAR(magnetic_variation_deg, 1) && a.mode == b.mode && a.nav_status == b.nav_status;
  }
  if (const auto* pa = std::get_if<Gst>(&x)) {
    const Gst &a = *pa, &b = std::get<Gst>(y);
    return a.talker == b.talker && nearTime(a.utc_time_s, b.utc_time_s) && NEAR(rms, 3) &&
           NEAR(sigma_major_m, 3) && NEAR(sigma_minor_m, 3) && NEAR(orientation_deg, 1) &&
           NEAR(sigma_lat_m, 3) && NEAR(sigma_lon_m, 3) && NEAR(sigma_alt_m, 3);
  }
  if (const auto* pa = std::get_if<Vtg>(&x)) {
    const Vtg &a = *pa, &b = std::get<Vtg>(y);
    return a.talker == b.talker && NEAR(course_true_deg, 2) && NEAR(course_magnetic_deg, 2) &&
           NEAR(speed_knots, 3) && NEAR(speed_kmh, 3) && a.mode == b.mode;
  }
  const Hdt &a = std::get<Hdt>(x), &b = std::get<Hdt>(y);
  return a.talker == b.talker && NEAR(heading_true_deg, 2);
}

void checkResult(const ParseResult& r) {
  switch (r.status) {
    case LineStatus::kSentence: {
      FUZZ_CHECK(r.sentence.has_value());
      const char* types[] = {"GGA", "RMC", "GST", "VTG", "HDT"};
      FUZZ_CHECK(r.type == types[r.sentence->index()]);
      const std::string again = write(*r.sentence);
      const ParseResult back = parseLine(again);
      if (back.status != LineStatus::kSentence)
        std::fprintf(stderr, "fuzz_nmea: written '%s' parses as %d: %s\n", again.c_str(),
                     static_cast<int>(back.status), back.error.c_str());
      FUZZ_CHECK(back.status == LineStatus::kSentence);
      FUZZ_CHECK(back.sentence && back.sentence->index() == r.sentence->index());
      if (!sameValues(*r.sentence, *back.sentence))
        std::fprintf(stderr, "fuzz_nmea: written '%s' reads back other values\n", again.c_str());
      FUZZ_CHECK(sameValues(*r.sentence, *back.sentence));
      break;
    }
    case LineStatus::kEmpty:
    case LineStatus::kComment:
    case LineStatus::kUnsupported:
      FUZZ_CHECK(!r.sentence.has_value());
      break;
    default:
      FUZZ_CHECK(!r.sentence.has_value() && !r.error.empty());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < kHeader) return 0;
  const char* stream = reinterpret_cast<const char*>(data + kHeader);
  const std::size_t n = size - kHeader;

  // The whole input as one line, and as a line with its end.
  checkResult(parseLine(std::string_view(stream, n)));

  LineSplitter whole, split;
  const std::vector<std::string> all = whole.feed(stream, n);
  std::vector<std::string> pieces;
  std::size_t pos = 0, k = 0;
  while (pos < n) {
    const std::size_t len = std::min<std::size_t>(n - pos, data[k++ % kHeader] + 1u);
    std::vector<std::string> lines = split.feed(stream + pos, len);
    pieces.insert(pieces.end(), lines.begin(), lines.end());
    pos += len;
  }
  FUZZ_CHECK(all == pieces);
  FUZZ_CHECK(sameStats(whole.stats(), split.stats()));
  FUZZ_CHECK(whole.stats().lines == all.size());

  Parser parser;
  for (const std::string& line : all) {
    checkLine(line);
    const ParseResult r = parser.parse(line);
    checkResult(r);
    const ParseResult with_crlf = parseLine(line + "\r\n");
    FUZZ_CHECK(with_crlf.status == r.status && with_crlf.type == r.type);
  }
  const ParserStats& s = parser.stats();
  FUZZ_CHECK(s.lines == all.size());
  FUZZ_CHECK(s.sentences + s.empty + s.comments + s.unsupported + s.checksum_missing +
                 s.checksum_errors + s.malformed + s.not_nmea ==
             s.lines);
  FUZZ_CHECK(s.gga + s.rmc + s.gst + s.vtg + s.hdt == s.sentences);
  return 0;
}

// Custom mutator: libFuzzer's own mutations, then (every other time) the checksum of each
// "$...*hh" sentence in the stream recomputed, so that mutated fields get past the checksum
// check and reach the field parsers.
extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);
extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size,
                                               std::size_t max_size, unsigned int seed) {
  size = LLVMFuzzerMutate(data, size, max_size);
  if ((seed & 1u) == 0) return size;
  std::size_t i = kHeader;
  while (i < size) {
    if (data[i] != '$') {
      ++i;
      continue;
    }
    std::size_t j = i + 1;
    unsigned x = 0;
    while (j < size && data[j] != '*' && data[j] != '$' && data[j] != '\r' && data[j] != '\n')
      x ^= data[j++];
    if (j + 2 < size && data[j] == '*') {
      static const char kHex[] = "0123456789ABCDEF";
      data[j + 1] = static_cast<std::uint8_t>(kHex[(x >> 4) & 0xFu]);
      data[j + 2] = static_cast<std::uint8_t>(kHex[x & 0xFu]);
    }
    i = j;
  }
  return size;
}
