#include "orchard_drivers/nmea.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace orchard_drivers {
namespace nmea {

namespace {

/// Internal: a field that cannot be parsed; becomes LineStatus::kMalformed.
struct FieldError {
  std::string message;
};

class Fields {
 public:
  Fields(std::string type, std::vector<std::string_view> fields)
      : type_(std::move(type)), f_(std::move(fields)) {}

  /// Field i (1 = first after the address); missing trailing fields read as empty.
  std::string_view raw(std::size_t i) const { return i < f_.size() ? f_[i] : std::string_view(); }
  std::size_t size() const { return f_.size() - 1; }

  [[noreturn]] void fail(const char* field, std::string_view value, const char* why) const {
    throw FieldError{type_ + " field " + field + ": value '" + std::string(value) + "': " + why};
  }

  double number(std::size_t i, const char* field) const {
    const std::string_view s = raw(i);
    if (s.empty()) return kNaN;
    // Digits with at most one '.', optional sign; no exponent, no inf/nan.
    std::size_t k = (s[0] == '-' || s[0] == '+') ? 1 : 0;
    bool digit = false, dot = false;
    for (std::size_t j = k; j < s.size(); ++j) {
      if (s[j] >= '0' && s[j] <= '9') {
        digit = true;
      } else if (s[j] == '.' && !dot) {
        dot = true;
      } else {
        fail(field, s, "not a decimal number");
      }
    }
    if (!digit) fail(field, s, "not a decimal number");
    double v = 0.0;
    const char* begin = s.data() + (s[0] == '+' ? 1 : 0);
    const auto r = std::from_chars(begin, s.data() + s.size(), v, std::chars_format::fixed);
    if (r.ec != std::errc() || r.ptr != s.data() + s.size()) fail(field, s, "not a decimal number");
    return v;
  }

  double nonNegative(std::size_t i, const char* field) const {
    const double v = number(i, field);
    if (v < 0.0) fail(field, raw(i), "negative");
    return v;
  }

  long integer(std::size_t i, const char* field, long min, long max, long empty) const {
    const std::string_view s = raw(i);
    if (s.empty()) return empty;
    long v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec != std::errc() || r.ptr != s.data() + s.size()) fail(field, s, "not an integer");
    if (v < min || v > max)
      fail(field, s, ("outside " + std::to_string(min) + ".." + std::to_string(max)).c_str());
    return v;
  }

  char character(std::size_t i, const char* field) const {
    const std::string_view s = raw(i);
    if (s.empty()) return '\0';
    if (s.size() != 1) fail(field, s, "not a single character");
    return s[0];
  }

  /// hhmmss[.sss] -> seconds of the day.
  double time(std::size_t i, const char* field) const {
    const std::string_view s = raw(i);
    if (s.empty()) return kNaN;
    if (s.size() < 6) fail(field, s, "not hhmmss[.ss]");
    for (std::size_t j = 0; j < 6; ++j)
      if (s[j] < '0' || s[j] > '9') fail(field, s, "not hhmmss[.ss]");
    const int hh = (s[0] - '0') * 10 + (s[1] - '0');
    const int mm = (s[2] - '0') * 10 + (s[3] - '0');
    const double ss = Fields(type_, {"", s.substr(4)}).number(1, field);
    if (hh > 23 || mm > 59 || ss >= 61.0) fail(field, s, "not a time of day");
    return hh * 3600.0 + mm * 60.0 + ss;
  }

  /// ddmm.mmm + N/S (or dddmm.mmm + E/W) -> signed degrees; both empty -> NaN.
  double angle(std::size_t i, const char* field, const char* hemisphere_field, char positive,
               char negative, double max_deg) const {
    const std::string_view s = raw(i), h = raw(i + 1);
    if (s.empty() && h.empty()) return kNaN;
    if (s.empty()) fail(field, s, "empty but the hemisphere is given");
    const double v = nonNegative(i, field);
    const double deg = std::floor(v / 100.0);
    const double minutes = v - 100.0 * deg;
    if (minutes >= 60.0) fail(field, s, "minutes >= 60");
    const double value = deg + minutes / 60.0;
    if (value > max_deg) fail(field, s, "out of range");
    if (h.size() != 1 || (h[0] != positive && h[0] != negative))
      fail(hemisphere_field, h, (std::string("not ") + positive + " or " + negative).c_str());
    return h[0] == negative ? -value : value;
  }

 private:
  std::string type_;
  std::vector<std::string_view> f_;
};

std::vector<std::string_view> split(std::string_view body) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = body.find(',', start);
    if (comma == std::string_view::npos) {
      out.push_back(body.substr(start));
      return out;
    }
    out.push_back(body.substr(start, comma - start));
    start = comma + 1;
  }
}

int hexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

Gga parseGga(const Fields& f, std::string talker) {
  Gga g;
  g.talker = std::move(talker);
  g.utc_time_s = f.time(1, "time");
  g.latitude_deg = f.angle(2, "latitude", "N/S", 'N', 'S', 90.0);
  g.longitude_deg = f.angle(4, "longitude", "E/W", 'E', 'W', 180.0);
  g.quality = static_cast<std::uint8_t>(f.integer(6, "quality", 0, 9, 0));
  g.satellites = static_cast<int>(f.integer(7, "satellites", 0, 99, 0));
  g.hdop = f.nonNegative(8, "hdop");
  g.altitude_msl_m = f.number(9, "altitude");
  g.geoid_separation_m = f.number(11, "geoid separation");
  g.dgps_age_s = f.nonNegative(13, "dgps age");
  g.dgps_station = static_cast<int>(f.integer(14, "dgps station", 0, 1023, -1));
  return g;
}

Rmc parseRmc(const Fields& f, std::string talker) {
  Rmc r;
  r.talker = std::move(talker);
  r.utc_time_s = f.time(1, "time");
  const char status = f.character(2, "status");
  if (status != 'A' && status != 'V') f.fail("status", f.raw(2), "not A or V");
  r.valid = status == 'A';
  r.latitude_deg = f.angle(3, "latitude", "N/S", 'N', 'S', 90.0);
  r.longitude_deg = f.angle(5, "longitude", "E/W", 'E', 'W', 180.0);
  r.speed_mps = f.nonNegative(7, "speed") * kKnotToMps;
  r.course_deg = f.number(8, "course");
  const std::string_view d = f.raw(9);
  if (!d.empty()) {
    bool digits = d.size() == 6;
    for (char c : d) digits = digits && c >= '0' && c <= '9';
    if (!digits) f.fail("date", d, "not ddmmyy");
    r.day = (d[0] - '0') * 10 + (d[1] - '0');
    r.month = (d[2] - '0') * 10 + (d[3] - '0');
    const int yy = (d[4] - '0') * 10 + (d[5] - '0');
    r.year = yy < 80 ? 2000 + yy : 1900 + yy;
    if (r.day < 1 || r.day > 31 || r.month < 1 || r.month > 12) f.fail("date", d, "not a date");
  }
  const double var = f.nonNegative(10, "magnetic variation");
  const char var_dir = f.character(11, "magnetic variation E/W");
  if (!std::isnan(var)) {
    if (var_dir != 'E' && var_dir != 'W') f.fail("magnetic variation E/W", f.raw(11), "not E or W");
    r.magnetic_variation_deg = var_dir == 'W' ? -var : var;
  }
  r.mode = f.character(12, "mode");
  r.nav_status = f.character(13, "navigational status");
  return r;
}

Gst parseGst(const Fields& f, std::string talker) {
  Gst g;
  g.talker = std::move(talker);
  g.utc_time_s = f.time(1, "time");
  g.rms = f.nonNegative(2, "rms");
  g.sigma_major_m = f.nonNegative(3, "sigma major");
  g.sigma_minor_m = f.nonNegative(4, "sigma minor");
  g.orientation_deg = f.number(5, "orientation");
  g.sigma_lat_m = f.nonNegative(6, "sigma latitude");
  g.sigma_lon_m = f.nonNegative(7, "sigma longitude");
  g.sigma_alt_m = f.nonNegative(8, "sigma altitude");
  return g;
}

Vtg parseVtg(const Fields& f, std::string talker) {
  Vtg v;
  v.talker = std::move(talker);
  if (f.size() == 4) {  // NMEA < 2.0: course T, course M, knots, km/h without unit letters
    v.course_true_deg = f.number(1, "course true");
    v.course_magnetic_deg = f.number(2, "course magnetic");
    v.speed_knots = f.nonNegative(3, "speed knots");
    v.speed_kmh = f.nonNegative(4, "speed km/h");
    return v;
  }
  v.course_true_deg = f.number(1, "course true");
  v.course_magnetic_deg = f.number(3, "course magnetic");
  v.speed_knots = f.nonNegative(5, "speed knots");
  v.speed_kmh = f.nonNegative(7, "speed km/h");
  v.mode = f.character(9, "mode");
  return v;
}

Hdt parseHdt(const Fields& f, std::string talker) {
  Hdt h;
  h.talker = std::move(talker);
  h.heading_true_deg = f.number(1, "heading");
  return h;
}

bool upper(char c) { return c >= 'A' && c <= 'Z'; }

}  // namespace

ParseResult parseLine(std::string_view line) {
  ParseResult r;
  while (!line.empty() && (line.back() == '\r' || line.back() == '\n' || line.back() == ' '))
    line.remove_suffix(1);
  if (line.empty()) {
    r.status = LineStatus::kEmpty;
    return r;
  }
  if (line[0] == '#') {
    r.status = LineStatus::kComment;
    return r;
  }
  if (line[0] != '$') {
    r.status = LineStatus::kNotNmea;
    r.error = "line does not start with '$': '" + std::string(line.substr(0, 20)) + "'";
    return r;
  }
  const std::size_t star = line.rfind('*');
  if (star == std::string_view::npos) {
    r.status = LineStatus::kNoChecksum;
    r.error = "no checksum (*hh) in '" + std::string(line.substr(0, 20)) + "...'";
    return r;
  }
  const std::string_view body = line.substr(1, star - 1);
  const std::string_view given = line.substr(star + 1);
  const std::string expected = checksum(body);
  if (given.size() != 2 || hexDigit(given[0]) < 0 || hexDigit(given[1]) < 0) {
    r.status = LineStatus::kBadChecksum;
    r.error = "checksum field: value '" + std::string(given) + "': not two hex digits";
    return r;
  }
  if (hexDigit(given[0]) * 16 + hexDigit(given[1]) != std::stoi(expected, nullptr, 16)) {
    r.status = LineStatus::kBadChecksum;
    r.error = "checksum field: value '" + std::string(given) + "': computed " + expected;
    return r;
  }
  const std::vector<std::string_view> fields = split(body);
  const std::string_view address = fields[0];
  if (!address.empty() && address[0] == 'P') {  // proprietary sentence ($PSTI, $PUBX, ...)
    r.status = LineStatus::kUnsupported;
    r.type = std::string(address);
    return r;
  }
  if (address.size() != 5 || !upper(address[0]) || !upper(address[1]) || !upper(address[2]) ||
      !upper(address[3]) || !upper(address[4])) {
    r.status = LineStatus::kMalformed;
    r.error = "address field: value '" + std::string(address) + "': not talker + type (e.g. GPGGA)";
    return r;
  }
  std::string talker(address.substr(0, 2));
  r.type = std::string(address.substr(2));
  const Fields f(r.type, fields);
  try {
    if (r.type == "GGA") {
      r.sentence = parseGga(f, std::move(talker));
    } else if (r.type == "RMC") {
      r.sentence = parseRmc(f, std::move(talker));
    } else if (r.type == "GST") {
      r.sentence = parseGst(f, std::move(talker));
    } else if (r.type == "VTG") {
      r.sentence = parseVtg(f, std::move(talker));
    } else if (r.type == "HDT") {
      r.sentence = parseHdt(f, std::move(talker));
    } else {
      r.status = LineStatus::kUnsupported;
      return r;
    }
  } catch (const FieldError& e) {
    r.status = LineStatus::kMalformed;
    r.error = e.message;
    return r;
  }
  r.status = LineStatus::kSentence;
  return r;
}

ParseResult Parser::parse(std::string_view line) {
  ParseResult r = parseLine(line);
  ++stats_.lines;
  switch (r.status) {
    case LineStatus::kSentence:
      ++stats_.sentences;
      if (r.type == "GGA") ++stats_.gga;
      if (r.type == "RMC") ++stats_.rmc;
      if (r.type == "GST") ++stats_.gst;
      if (r.type == "VTG") ++stats_.vtg;
      if (r.type == "HDT") ++stats_.hdt;
      break;
    case LineStatus::kEmpty:
      ++stats_.empty;
      break;
    case LineStatus::kComment:
      ++stats_.comments;
      break;
    case LineStatus::kUnsupported:
      ++stats_.unsupported;
      break;
    case LineStatus::kNoChecksum:
      ++stats_.checksum_missing;
      break;
    case LineStatus::kBadChecksum:
      ++stats_.checksum_errors;
      break;
    case LineStatus::kMalformed:
      ++stats_.malformed;
      break;
    case LineStatus::kNotNmea:
      ++stats_.not_nmea;
      break;
  }
  return r;
}

// ---------------------------------------------------------------- line splitter

void LineSplitter::reset() {
  line_.clear();
  overlong_ = hunting_ = false;
}

std::vector<std::string> LineSplitter::feed(const char* data, std::size_t n) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) {
    const char c = data[i];
    const auto uc = static_cast<unsigned char>(c);
    if (c == '\r' || c == '\n') {
      if (!overlong_ && !line_.empty()) {
        out.push_back(std::move(line_));
        ++stats_.lines;
      }
      line_.clear();
      overlong_ = hunting_ = false;
      continue;
    }
    if (c == '$') {
      if (overlong_ || hunting_) {
        overlong_ = hunting_ = false;
      } else if (!line_.empty() && line_[0] != '#') {
        stats_.garbage_bytes += line_.size();
        line_.clear();
      }
      if (line_.empty()) {
        line_.push_back(c);
        continue;
      }
    }
    if (overlong_) continue;
    if (hunting_ || uc < 0x20 || uc == 0x7F) {  // control character: this line is damaged
      stats_.garbage_bytes += line_.size() + 1;
      line_.clear();
      hunting_ = true;
      continue;
    }
    if (line_.size() >= kMaxLineLength) {
      ++stats_.overlong_lines;
      line_.clear();
      overlong_ = true;
      continue;
    }
    line_.push_back(c);
  }
  return out;
}

// ---------------------------------------------------------------- writer

std::string checksum(std::string_view body) {
  unsigned x = 0;
  for (char c : body) x ^= static_cast<unsigned char>(c);
  char buf[3];
  std::snprintf(buf, sizeof buf, "%02X", x & 0xFFu);
  return buf;
}

std::string sentence(std::string_view body) {
  std::string s = "$";
  s += body;
  s += '*';
  s += checksum(body);
  s += "\r\n";
  return s;
}

namespace {

std::string num(double v, int decimals) {
  if (std::isnan(v)) return "";
  // Sized by snprintf itself: "%.*f" of a large value has hundreds of digits, and a fixed
  // buffer would silently cut them (found by fuzz_nmea; test_fuzz_regressions.cpp).
  const int n = std::snprintf(nullptr, 0, "%.*f", decimals, v);
  std::string s(static_cast<std::size_t>(n), '\0');
  std::snprintf(s.data(), s.size() + 1, "%.*f", decimals, v);
  return s;
}

std::string timeField(double t) {
  if (std::isnan(t)) return "";
  long long cs = std::llround(t * 100.0) % 8640000LL;
  if (cs < 0) cs += 8640000LL;
  char buf[16];
  std::snprintf(buf, sizeof buf, "%02lld%02lld%02lld.%02lld", cs / 360000, cs / 6000 % 60,
                cs / 100 % 60, cs % 100);
  return buf;
}

/// "ddmm.mmmmmmm,N" (or "dddmm.mmmmmmm,E"); ",," when NaN.
std::string angleFields(double deg, int deg_digits, char positive, char negative) {
  if (std::isnan(deg)) return ",";
  const double a = std::fabs(deg);
  long long d = static_cast<long long>(std::floor(a));
  long long m = std::llround((a - static_cast<double>(d)) * 60.0 * 1e7);  // 1e-7 minute
  if (m >= 600000000LL) {
    ++d;
    m -= 600000000LL;
  }
  char buf[80];
  std::snprintf(buf, sizeof buf, "%0*lld%02lld.%07lld,%c", deg_digits, d, m / 10000000LL,
                m % 10000000LL, deg < 0 ? negative : positive);
  return buf;
}

std::string withUnit(double v, int decimals, const char* unit) {
  return std::isnan(v) ? "," : num(v, decimals) + "," + unit;
}

std::string charField(char c) { return c ? std::string(1, c) : std::string(); }

}  // namespace

std::string writeGga(const Gga& g) {
  char sats[16];
  std::snprintf(sats, sizeof sats, "%02d", g.satellites);
  char station[16] = "";
  if (g.dgps_station >= 0) std::snprintf(station, sizeof station, "%04d", g.dgps_station);
  return sentence(
      g.talker + "GGA," + timeField(g.utc_time_s) + "," + angleFields(g.latitude_deg, 2, 'N', 'S') +
      "," + angleFields(g.longitude_deg, 3, 'E', 'W') + "," + std::to_string(g.quality) + "," +
      sats + "," + num(g.hdop, 2) + "," + withUnit(g.altitude_msl_m, 3, "M") + "," +
      withUnit(g.geoid_separation_m, 3, "M") + "," + num(g.dgps_age_s, 1) + "," + station);
}

std::string writeRmc(const Rmc& r) {
  std::string date;
  if (r.day > 0) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%02d%02d%02d", r.day, r.month, r.year % 100);
    date = buf;
  }
  std::string var = ",";
  if (!std::isnan(r.magnetic_variation_deg))
    var = num(std::fabs(r.magnetic_variation_deg), 1) + "," +
          (r.magnetic_variation_deg < 0 ? "W" : "E");
  std::string body =
      r.talker + "RMC," + timeField(r.utc_time_s) + "," + (r.valid ? "A" : "V") + "," +
      angleFields(r.latitude_deg, 2, 'N', 'S') + "," + angleFields(r.longitude_deg, 3, 'E', 'W') +
      "," + num(r.speed_mps / kKnotToMps, 3) + "," + num(r.course_deg, 2) + "," + date + "," + var;
  if (r.mode || r.nav_status) {  // a navigational status needs the mode field before it
    body += "," + charField(r.mode);
    if (r.nav_status) body += "," + charField(r.nav_status);
  }
  return sentence(body);
}

std::string writeGst(const Gst& g) {
  return sentence(g.talker + "GST," + timeField(g.utc_time_s) + "," + num(g.rms, 3) + "," +
                  num(g.sigma_major_m, 3) + "," + num(g.sigma_minor_m, 3) + "," +
                  num(g.orientation_deg, 1) + "," + num(g.sigma_lat_m, 3) + "," +
                  num(g.sigma_lon_m, 3) + "," + num(g.sigma_alt_m, 3));
}

std::string writeVtg(const Vtg& v) {
  std::string body = v.talker + "VTG," + num(v.course_true_deg, 2) + ",T," +
                     num(v.course_magnetic_deg, 2) + ",M," + num(v.speed_knots, 3) + ",N," +
                     num(v.speed_kmh, 3) + ",K";
  if (v.mode) body += "," + charField(v.mode);
  return sentence(body);
}

std::string writeHdt(const Hdt& h) {
  return sentence(h.talker + "HDT," + num(h.heading_true_deg, 2) + ",T");
}

}  // namespace nmea
}  // namespace orchard_drivers
