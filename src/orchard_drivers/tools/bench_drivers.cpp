// Throughput of the driver cores (scripts/benchmark runs it): LMS-200 telegram framing and
// decoding, NMEA splitting and parsing, and stereo matching at 640x480 on the real Aloe pair.
// Prints "name value unit" lines.
#include <chrono>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "orchard_drivers/lms200_protocol.hpp"
#include "orchard_drivers/nmea.hpp"
#include "orchard_drivers/stereo_matcher.hpp"

using namespace orchard_drivers;
using Clock = std::chrono::steady_clock;

static double seconds(Clock::time_point a) {
  return std::chrono::duration<double>(Clock::now() - a).count();
}

int main(int argc, char** argv) {
  const std::string data = argc > 1 ? argv[1] : "";
  // LMS-200: 361-value mm telegrams, streamed in 64-byte chunks as a UART delivers them.
  std::vector<float> ranges(361);
  for (std::size_t i = 0; i < ranges.size(); ++i) ranges[i] = 1.0f + 0.01f * (i % 400);
  lms200::Bytes stream;
  for (int k = 0; k < 2000; ++k) {
    const auto t = lms200::encodeMeasuredValues(ranges);
    stream.insert(stream.end(), t.begin(), t.end());
  }
  lms200::TelegramDecoder dec;
  std::size_t decoded = 0;
  auto t0 = Clock::now();
  for (int rep = 0; rep < 5; ++rep) {
    for (std::size_t off = 0; off < stream.size(); off += 64) {
      const std::size_t n = std::min<std::size_t>(64, stream.size() - off);
      for (const auto& e : dec.feed(stream.data() + off, n)) {
        decoded += lms200::decodeMeasuredValues(e.telegram).ranges_m.size() == 361 ? 1 : 0;
      }
    }
  }
  std::printf("lms200_telegrams_per_s %.1f 1/s\n", decoded / seconds(t0));

  // NMEA: a receiver's epoch (GGA, RMC, GST, VTG) split in 32-byte chunks.
  nmea::Gga gga;
  gga.utc_time_s = 36000.0;
  gga.latitude_deg = 55.67;
  gga.longitude_deg = 12.3;
  gga.quality = 4;
  gga.satellites = 14;
  gga.hdop = 0.5;
  gga.altitude_msl_m = 30.0;
  gga.geoid_separation_m = 39.0;
  nmea::Rmc rmc;
  rmc.utc_time_s = 36000.0;
  rmc.valid = true;
  rmc.latitude_deg = 55.67;
  rmc.longitude_deg = 12.3;
  rmc.speed_mps = 1.5;
  rmc.course_deg = 3.0;
  rmc.day = 15;
  rmc.month = 6;
  rmc.year = 2026;
  nmea::Gst gst;
  gst.utc_time_s = 36000.0;
  gst.sigma_lat_m = gst.sigma_lon_m = 0.02;
  gst.sigma_alt_m = 0.04;
  nmea::Vtg vtg;
  vtg.course_true_deg = 3.0;
  vtg.speed_knots = 2.9;
  vtg.speed_kmh = 5.4;
  std::string epoch =
      nmea::writeGga(gga) + nmea::writeRmc(rmc) + nmea::writeGst(gst) + nmea::writeVtg(vtg);
  std::string text;
  for (int k = 0; k < 20000; ++k) text += epoch;
  nmea::LineSplitter split;
  nmea::Parser parser;
  std::size_t lines = 0;
  t0 = Clock::now();
  for (std::size_t off = 0; off < text.size(); off += 32) {
    for (const auto& l :
         split.feed(text.data() + off, std::min<std::size_t>(32, text.size() - off))) {
      lines += parser.parse(l).sentence ? 1 : 0;
    }
  }
  std::printf("nmea_lines_per_s %.1f 1/s\n", lines / seconds(t0));

  // Stereo: the real Aloe pair resized to 640x480, the default launch parameters.
  cv::Mat l = cv::imread(data + "/stereo/aloeL.jpg", cv::IMREAD_GRAYSCALE);
  cv::Mat r = cv::imread(data + "/stereo/aloeR.jpg", cv::IMREAD_GRAYSCALE);
  if (l.empty() || r.empty()) {
    std::fprintf(stderr, "bench_drivers: cannot read %s/stereo/aloe[LR].jpg\n", data.c_str());
    return 1;
  }
  cv::resize(l, l, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  cv::resize(r, r, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  StereoParams p;
  p.num_disparities = 64;
  p.block_size = 5;
  StereoMatcher m(p);
  const auto q = makeReprojectionMatrix(457.0, 457.0, 320.0, 240.0, 0.12);
  m.cloud(l, r, q);  // warm-up
  const int frames = 10;
  t0 = Clock::now();
  std::size_t points = 0;
  for (int k = 0; k < frames; ++k) points += m.cloud(l, r, q).size();
  std::printf("stereo_frames_per_s %.2f 1/s\n", frames / seconds(t0));
  std::printf("stereo_points_per_frame %.0f points\n", static_cast<double>(points) / frames);
  return 0;
}
