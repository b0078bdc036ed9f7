// NMEA 0183 parsing and writing for the GNSS receiver, ROS-free.
//
// A sentence is "$" + address (2-letter talker + 3-letter type) + ",field"... + "*" + two hex
// digits, the XOR of every character between '$' and '*'. Sentences without a checksum or with
// a wrong one are rejected and counted. Types are recognised whatever the talker (GP, GN, GL,
// GA, GB, BD, ...): GGA, RMC, GST, VTG, HDT. Empty fields (no fix yet) give NaN / defaults.
// Numbers use '.' and no exponent; a field that is not a valid number, time, date or
// hemisphere makes the whole sentence malformed, with an error naming the field and value.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace orchard_drivers {
namespace nmea {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaxLineLength = 256;  ///< longer lines are dropped (NMEA itself: 82)
constexpr double kKnotToMps = 1852.0 / 3600.0;

/// GGA: fix data.
struct Gga {
  std::string talker = "GP";
  double utc_time_s = kNaN;     ///< seconds since 00:00 UTC of the (unknown) day
  double latitude_deg = kNaN;   ///< north positive
  double longitude_deg = kNaN;  ///< east positive
  std::uint8_t quality = 0;     ///< as received: 0 none, 1 single, 2 DGPS, 4 RTK fixed, 5 float..
  int satellites = 0;           ///< in use
  double hdop = kNaN;
  double altitude_msl_m = kNaN;      ///< antenna altitude above mean sea level (geoid)
  double geoid_separation_m = kNaN;  ///< geoid height above the WGS84 ellipsoid
  double dgps_age_s = kNaN;
  int dgps_station = -1;  ///< -1 when empty
  bool hasPosition() const { return !std::isnan(latitude_deg) && quality != 0; }
  /// Height above the WGS84 ellipsoid = altitude + separation (what NavSatFix carries, see
  /// INTERFACES.md); NaN when either is missing.
  double ellipsoidalAltitude() const { return altitude_msl_m + geoid_separation_m; }
};

/// RMC: recommended minimum data.
struct Rmc {
  std::string talker = "GP";
  double utc_time_s = kNaN;
  bool valid = false;  ///< status 'A' (active); 'V' = void
  double latitude_deg = kNaN;
  double longitude_deg = kNaN;
  double speed_mps = kNaN;           ///< speed over ground (sent in knots)
  double course_deg = kNaN;          ///< course over ground, true
  int day = 0, month = 0, year = 0;  ///< 0 when the date is empty; year 4 digits (yy < 80: 20yy)
  double magnetic_variation_deg = kNaN;  ///< east positive
  char mode = '\0';        ///< NMEA 2.3 mode indicator (A, D, E, F, R, N, ...), '\0' if absent
  char nav_status = '\0';  ///< NMEA 4.1 navigational status, '\0' if absent
};

/// GST: pseudorange error statistics (1-sigma, metres).
struct Gst {
  std::string talker = "GP";
  double utc_time_s = kNaN;
  double rms = kNaN;  ///< RMS of the pseudorange residuals
  double sigma_major_m = kNaN;
  double sigma_minor_m = kNaN;
  double orientation_deg = kNaN;  ///< of the semi-major axis, from true north
  double sigma_lat_m = kNaN;
  double sigma_lon_m = kNaN;
  double sigma_alt_m = kNaN;
};

/// VTG: course and speed over ground.
struct Vtg {
  std::string talker = "GP";
  double course_true_deg = kNaN;
  double course_magnetic_deg = kNaN;
  double speed_knots = kNaN;
  double speed_kmh = kNaN;
  char mode = '\0';
  /// m/s from km/h when present, else from knots.
  double speedMps() const {
    return !std::isnan(speed_kmh) ? speed_kmh / 3.6 : speed_knots * kKnotToMps;
  }
};

/// HDT: true heading.
struct Hdt {
  std::string talker = "GP";
  double heading_true_deg = kNaN;
};

using Sentence = std::variant<Gga, Rmc, Gst, Vtg, Hdt>;

enum class LineStatus {
  kSentence,     ///< a supported sentence, parsed
  kEmpty,        ///< blank line
  kComment,      ///< starts with '#' (as in gpsd's regression logs)
  kUnsupported,  ///< valid checksum, a type not handled here (GSV, GSA, ZDA, $P..., ...)
  kNoChecksum,   ///< no "*hh" at the end
  kBadChecksum,  ///< checksum does not match
  kMalformed,    ///< checksum ok but a field is invalid or missing
  kNotNmea,      ///< does not start with '$'
};

struct ParseResult {
  LineStatus status = LineStatus::kEmpty;
  std::optional<Sentence> sentence;
  std::string type;   ///< "GGA", "GSV", ... when the address could be read
  std::string error;  ///< for kNoChecksum .. kNotNmea: what is wrong, naming field and value
};

/// Parses one line (without or with a trailing CR/LF). Never throws.
ParseResult parseLine(std::string_view line);

struct ParserStats {
  std::uint64_t lines = 0;
  std::uint64_t sentences = 0;  ///< supported sentences parsed
  std::uint64_t gga = 0, rmc = 0, gst = 0, vtg = 0, hdt = 0;
  std::uint64_t empty = 0, comments = 0, unsupported = 0;
  std::uint64_t checksum_missing = 0, checksum_errors = 0, malformed = 0, not_nmea = 0;
};

/// parseLine with counters (for /diagnostics).
class Parser {
 public:
  ParseResult parse(std::string_view line);
  const ParserStats& stats() const { return stats_; }

 private:
  ParserStats stats_;
};

struct SplitterStats {
  std::uint64_t lines = 0;           ///< lines emitted
  std::uint64_t overlong_lines = 0;  ///< lines longer than kMaxLineLength, dropped
  std::uint64_t garbage_bytes = 0;   ///< bytes dropped before a '$' or with control characters
};

/// Splits a byte stream (chunks split anywhere) into lines. A line ends at CR or LF (CRLF,
/// LFCR, lone CR or LF; empty lines are skipped). A '$' inside a line starts a new line and
/// the bytes before it are garbage (a sentence whose end was lost), except in '#' comment
/// lines. A control character (other than CR/LF) makes the line garbage: it and everything
/// up to the next '$' or line end are dropped. A line longer than kMaxLineLength is dropped
/// and counted; a following '$' or line end resyncs. Bytes >= 0x80 pass (UTF-8 comments);
/// in a sentence the checksum catches them.
class LineSplitter {
 public:
  std::vector<std::string> feed(const char* data, std::size_t n);
  std::vector<std::string> feed(std::string_view s) { return feed(s.data(), s.size()); }
  void reset();
  const SplitterStats& stats() const { return stats_; }

 private:
  std::string line_;
  bool overlong_ = false;
  bool hunting_ = false;  ///< after a control character: drop until '$' or line end
  SplitterStats stats_;
};

// ---------------------------------------------------------------- writer (emulation)
/// The two upper-case hex digits of the checksum of `body` (the characters between '$' and
/// '*').
std::string checksum(std::string_view body);
/// "$" + body + "*" + checksum + "\r\n".
std::string sentence(std::string_view body);

/// Complete sentences with checksum and CRLF. NaN fields are written empty; latitude and
/// longitude with 7 decimals of minutes (0.2 mm), time with 2 decimals of seconds.
std::string writeGga(const Gga& g);
std::string writeRmc(const Rmc& r);
std::string writeGst(const Gst& g);
std::string writeVtg(const Vtg& v);
std::string writeHdt(const Hdt& h);

}  // namespace nmea
}  // namespace orchard_drivers
