// Seed inputs for the fuzz targets, produced with the encoders and writers of the core (never
// copied from recorded logs): make_seeds DIR writes DIR/fuzz_lms200/, DIR/fuzz_nmea/ and
// DIR/fuzz_lms200_emulator/ in the input layout of each target (see the target's header
// comment). scripts/fuzz --seed merges them into the kept corpus.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "orchard_drivers/lms200_emulator.hpp"
#include "orchard_drivers/lms200_protocol.hpp"
#include "orchard_drivers/nmea.hpp"

using namespace orchard_drivers;
using lms200::Bytes;

namespace {

std::filesystem::path root;

void write(const std::string& target, const std::string& name, const Bytes& header,
           const Bytes& stream) {
  const auto dir = root / target;
  std::filesystem::create_directories(dir);
  std::ofstream f(dir / name, std::ios::binary);
  f.write(reinterpret_cast<const char*>(header.data()),
          static_cast<std::streamsize>(header.size()));
  f.write(reinterpret_cast<const char*>(stream.data()),
          static_cast<std::streamsize>(stream.size()));
}

Bytes cat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

Bytes text(const std::string& s) { return Bytes(s.begin(), s.end()); }

std::vector<float> ranges(std::size_t n, std::mt19937& rng) {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::uniform_real_distribution<float> u(0.0f, 9.0f);
  std::vector<float> r(n);
  for (std::size_t i = 0; i < n; ++i) r[i] = i % 17 == 3 ? inf : i % 23 == 5 ? nan : u(rng);
  return r;
}

void lms200Seeds() {
  using namespace lms200;
  const std::string t = "fuzz_lms200";
  const Bytes chunks_whole{255, 255, 255, 255}, chunks_small{0, 1, 6, 12};
  std::mt19937 rng(7);
  const Configuration cfg = Configuration::defaults();
  // Sensor replies of the start-up dialogue, ACKed, then a NAK.
  const Bytes dialogue = cat({{kAck},
                              encodeModeReply(0x00),
                              {kAck},
                              encodeModeReply(0x01),
                              {kAck},
                              encodeVariantReply(true, 180, 50),
                              {kAck},
                              encodeVariantReply(false, 100, 25),
                              {kAck},
                              encodeReadConfigReply(cfg),
                              {kAck},
                              encodeSetConfigReply(true, cfg, 0x10),
                              {kNak}});
  write(t, "dialogue", cat({{0x00}, chunks_whole}), dialogue);
  write(t, "dialogue_chunked", cat({{0x02}, chunks_small}), dialogue);
  // Measured values of every variant, inferred (sel 0x00) and configured (variant in sel).
  const unsigned counts[] = {101, 181, 201, 361, 401};
  const std::uint8_t configured[] = {3 << 5, 1 << 5, 4 << 5, 2 << 5, 5 << 5};
  for (int i = 0; i < 5; ++i) {
    EncodeOptions o;
    o.unit = i % 2 ? Unit::kCentimetre : Unit::kMillimetre;
    o.partial_scan_index = static_cast<std::uint8_t>(i % 4);
    o.status = static_cast<std::uint8_t>(i == 4 ? 0x80 : 0x00);
    const Bytes scan = encodeMeasuredValues(ranges(counts[i], rng), o);
    write(t, "scan" + std::to_string(counts[i]), cat({{0x00}, chunks_whole}), scan);
    write(t, "scan" + std::to_string(counts[i]) + "_configured",
          cat({{configured[i]}, chunks_small}), cat({scan, scan}));
  }
  // 14- and 15-bit range fields with flag bits, and a real-time index byte.
  std::vector<std::uint16_t> raw(181);
  for (std::size_t i = 0; i < raw.size(); ++i)
    raw[i] = static_cast<std::uint16_t>((i * 397) & 0xFFFF);
  write(t, "scan_flags14", cat({{0x04}, chunks_whole}), encodeMeasuredValuesRaw(raw));
  write(t, "scan_flags15", cat({{0x08}, chunks_whole}), encodeMeasuredValuesRaw(raw));
  Bytes rti_data{181 & 0xFF, 181 >> 8};
  for (std::uint16_t v : raw)
    rti_data.insert(rti_data.end(), {std::uint8_t(v), std::uint8_t(v >> 8)});
  rti_data.insert(rti_data.end(), {0x2A, 0x00});  // real-time index, status
  write(t, "scan_rti", cat({{0x10}, chunks_whole}),
        encodeTelegram(kSensorAddress, cmd::kMeasuredValues, rti_data));
  // Noise and a false STX in front of a telegram, 0x02 bytes inside the data.
  write(t, "noise", cat({{0x00}, chunks_small}),
        cat({{0x55, kStx, 0x80, 0x10, 0x00, kAck, kStx, 0x00},
             encodeModeReply(0x02, kStx),
             {kStx, kStx},
             encodeVariantReply(true, 100, 100, kStx)}));
  // Host requests (decoder expecting the host address).
  write(t, "requests", cat({{0x01}, chunks_small}),
        cat({requestInstallationMode(), requestBaudRate(38400), requestVariant(100, 25),
             requestReadConfiguration(), requestConfiguration(cfg.forMillimetres8m()),
             requestContinuousOutput(), requestStopContinuousOutput()}));
}

void nmeaSeeds() {
  using namespace nmea;
  const std::string t = "fuzz_nmea";
  Gga g;
  g.talker = "GN";
  g.utc_time_s = 12 * 3600 + 34 * 60 + 56.78;
  g.latitude_deg = 55.7855421;
  g.longitude_deg = -12.5216873;
  g.quality = 4;
  g.satellites = 17;
  g.hdop = 0.7;
  g.altitude_msl_m = 43.21;
  g.geoid_separation_m = 41.5;
  g.dgps_age_s = 1.2;
  g.dgps_station = 23;
  Gga empty_gga;
  Rmc r;
  r.utc_time_s = g.utc_time_s;
  r.valid = true;
  r.latitude_deg = -33.9;
  r.longitude_deg = 151.2;
  r.speed_mps = 1.5;
  r.course_deg = 271.3;
  r.day = 13, r.month = 12, r.year = 2026;
  r.magnetic_variation_deg = -2.5;
  r.mode = 'R';
  r.nav_status = 'S';
  Rmc void_rmc;
  Gst s;
  s.utc_time_s = 3600;
  s.rms = 0.5, s.sigma_major_m = 0.02, s.sigma_minor_m = 0.01, s.orientation_deg = 45.0;
  s.sigma_lat_m = 0.015, s.sigma_lon_m = 0.012, s.sigma_alt_m = 0.03;
  Vtg v;
  v.course_true_deg = 10.0, v.course_magnetic_deg = 8.0, v.speed_knots = 2.0, v.speed_kmh = 3.7;
  v.mode = 'A';
  Hdt h;
  h.heading_true_deg = 359.99;
  const Bytes whole{255, 255}, small{0, 9};
  write(t, "gga", whole, text(writeGga(g)));
  write(t, "gga_empty", whole, text(writeGga(empty_gga)));
  Rmc status_only = r;  // NMEA 4.1 navigational status with an empty mode field
  status_only.mode = '\0';
  write(t, "rmc", small, text(writeRmc(r) + writeRmc(void_rmc) + writeRmc(status_only)));
  write(t, "gst", whole, text(writeGst(s)));
  write(t, "vtg", whole, text(writeVtg(v) + sentence("GPVTG,10.0,8.0,2.0,3.7")));
  write(t, "hdt", whole, text(writeHdt(h)));
  write(t, "mixed", small,
        text("# comment $ with a dollar\n" + writeGga(g) + "\n\r" +
             sentence("GPGSV,3,1,11,03,03,111,00,04,15,270,00,06,01,010,00,13,06,292,00") +
             sentence("PUBX,00,081350.00,4717.113210,N") + "garbage$GPHDT,1.0,T*00\r\n" +
             writeRmc(r).substr(0, 30) + "\x01" + writeVtg(v) + "GPGGA no dollar\n" +
             "$GPGGA,123456,5546.1,N,01231.3,E,1,05,1.0,10.0,M,40.0,M,,*7F\n" +
             std::string(300, 'x') + "\n"));
}

void emulatorSeeds() {
  using namespace lms200;
  const std::string t = "fuzz_lms200_emulator";
  const Configuration cfg = Configuration::defaults();
  const Bytes dialogue = cat(
      {requestInstallationMode("WRONG_PW"), requestConfiguration(cfg.forMillimetres8m()),
       requestInstallationMode(), requestBaudRate(500000), requestVariant(100, 25),
       requestReadConfiguration(), requestConfiguration(cfg.forMillimetres8m()),
       requestContinuousOutput(), encodeTelegram(kHostAddress, cmd::kSetVariant, {90, 0, 25, 0}),
       requestStopContinuousOutput(), requestBaudRate(9600)});
  write(t, "dialogue", {0x00, 255, 255}, dialogue);
  write(t, "dialogue_chunked", {0x02, 0, 4}, dialogue);
  // Requests the sensor refuses (NAK): unknown command, wrong lengths; and noise.
  write(t, "refused", {0x01, 255, 255},
        cat({encodeTelegram(kHostAddress, 0x99, {}),
             encodeTelegram(kHostAddress, cmd::kModeChange, {}),
             encodeTelegram(kHostAddress, cmd::kSetVariant, {180, 0}),
             encodeTelegram(kHostAddress, cmd::kReadConfig, {1}),
             encodeTelegram(kHostAddress, cmd::kModeChange, {mode::kInstallation, 'S'}),
             {0x02, 0x80, 0x06, 0x15, 0x00},
             encodeTelegram(kHostAddress, cmd::kModeChange, {0x77})}));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_seeds DIR\n";
    return 2;
  }
  root = argv[1];
  lms200Seeds();
  nmeaSeeds();
  emulatorSeeds();
  return 0;
}
