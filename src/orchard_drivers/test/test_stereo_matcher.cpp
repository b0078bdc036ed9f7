// StereoMatcher: OpenCV SGBM on the real Middlebury "Aloe" pair against its ground truth,
// Q reprojection, the optical -> stereo_link convention, range filter, parameter errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "orchard_drivers/stereo_matcher.hpp"

namespace orchard_drivers {
namespace {

const std::string kData = std::string(ORCHARD_SHARED_DATA) + "/stereo/";
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

// Expects an std::invalid_argument whose message names `name` and `value`.
template <typename F>
void expectError(F f, const std::string& name, const std::string& value) {
  try {
    f();
    ADD_FAILURE() << "no error for " << name << " = " << value;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(name), std::string::npos) << what;
    EXPECT_NE(what.find(value), std::string::npos) << what;
  }
}

// Parameters for the full-size Aloe pair (1282 x 1110): its ground truth spans 43..211 px, so
// 32 + 192 = 224 covers it with a margin; 3WAY is the fast mode (0.5 s on 2 cores here).
StereoParams aloeParams() {
  StereoParams p;
  p.min_disparity = 32;
  p.num_disparities = 192;
  p.block_size = 5;
  p.uniqueness_ratio = 10;
  p.speckle_window_size = 100;
  p.speckle_range = 2;
  p.disp12_max_diff = 1;
  p.mode = SgbmMode::kThreeWay;
  return p;
}

TEST(StereoMatcher, AloeAgainstMiddleburyGroundTruth) {
  const cv::Mat left = cv::imread(kData + "aloeL.jpg", cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread(kData + "aloeR.jpg", cv::IMREAD_GRAYSCALE);
  const cv::Mat gt8 = cv::imread(kData + "aloeGT.png", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(left.empty()) << kData << "aloeL.jpg";
  ASSERT_FALSE(right.empty()) << kData << "aloeR.jpg";
  ASSERT_FALSE(gt8.empty()) << kData << "aloeGT.png";
  ASSERT_EQ(gt8.type(), CV_8UC1);
  ASSERT_EQ(gt8.size(), left.size());

  StereoMatcher matcher(aloeParams());
  const cv::Mat d = matcher.compute(left, right);
  ASSERT_EQ(d.type(), CV_32FC1);
  ASSERT_EQ(d.size(), left.size());

  // Scale of the ground-truth PNG: the median of gt / d over pixels where both exist. Middlebury
  // stores disparity * k with k an integer depending on the image size; the robust median must
  // sit on one of the plausible k (1..4) within 5 % (SGBM itself is ~7 % bad at 1 px here).
  std::vector<float> ratios;
  for (int v = 0; v < d.rows; ++v) {
    for (int u = 0; u < d.cols; ++u) {
      const float di = d.at<float>(v, u);
      const int g = gt8.at<std::uint8_t>(v, u);
      if (g > 0 && std::isfinite(di) && di > 0) ratios.push_back(static_cast<float>(g) / di);
    }
  }
  ASSERT_GT(ratios.size(), 100000u);
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  const double ratio = ratios[ratios.size() / 2];
  const double scale = std::round(ratio);
  std::printf("[ aloe     ] ground-truth scale: median gt/d = %.4f -> %g\n", ratio, scale);
  ASSERT_GE(scale, 1.0);
  ASSERT_LE(scale, 4.0);
  ASSERT_NEAR(ratio, scale, 0.05 * scale);

  // Bad pixels over GT-known pixels where SGBM gave a value; coverage over all GT-known pixels
  // and over those SGBM can match at all (u >= min_disparity + num_disparities: left of that
  // the right image holds no candidate for the whole search range, SGBM leaves it empty).
  const int band = matcher.params().min_disparity + matcher.params().num_disparities;
  long known = 0, known_band = 0, valued = 0, valued_band = 0, bad1 = 0, bad2 = 0;
  for (int v = 0; v < d.rows; ++v) {
    for (int u = 0; u < d.cols; ++u) {
      const int g = gt8.at<std::uint8_t>(v, u);
      if (g == 0) continue;  // unknown
      ++known;
      known_band += u >= band;
      const float di = d.at<float>(v, u);
      if (!std::isfinite(di)) continue;
      ++valued;
      valued_band += u >= band;
      const double err = std::abs(di - g / scale);
      bad1 += err > 1.0;
      bad2 += err > 2.0;
    }
  }
  const double bad1_rate = static_cast<double>(bad1) / valued;
  const double bad2_rate = static_cast<double>(bad2) / valued;
  const double coverage = static_cast<double>(valued) / known;
  const double coverage_band = static_cast<double>(valued_band) / known_band;
  std::printf(
      "[ aloe     ] bad > 1 px %.2f %%, bad > 2 px %.2f %%, coverage %.2f %% "
      "(%.2f %% where matchable)\n",
      100 * bad1_rate, 100 * bad2_rate, 100 * coverage, 100 * coverage_band);
  // Measured with OpenCV 4.6 (Debian 12): bad1 6.9 %, bad2 3.0 %, coverage 72.6 % overall and
  // 88.5 % where matchable. The Middlebury evaluation puts SGBM-class methods at roughly
  // 5-15 % bad pixels at 1 px on Aloe (non-occluded); our rate is over matched pixels only
  // (the left-right check drops most occlusions), so 12 % / 6 % bound it with a margin of
  // about 2x while still failing for a wrong scale, a shifted disparity (integer offset:
  // bad1 ~100 %) or a broken conversion from SGBM's fixed point (x16: ~100 %). Coverage: the
  // invalid band at the left edge is 224 of 1282 columns, hence 65 % overall, 80 % in the band.
  EXPECT_LT(bad1_rate, 0.12);
  EXPECT_LT(bad2_rate, 0.06);
  EXPECT_GT(coverage, 0.65);
  EXPECT_GT(coverage_band, 0.80);

  // Time per frame at 640 x 480 (printed, not asserted: it depends on the machine). Disparities
  // halve with the width: 16 + 112 covers 21..106 px.
  cv::Mat l640, r640;
  cv::resize(left, l640, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  cv::resize(right, r640, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
  StereoParams p640 = aloeParams();
  p640.min_disparity = 16;
  p640.num_disparities = 112;
  StereoMatcher m640(p640);
  for (SgbmMode mode : {SgbmMode::kThreeWay, SgbmMode::kSgbm}) {
    p640.mode = mode;
    m640 = StereoMatcher(p640);
    m640.compute(l640, r640);  // warm-up (allocations)
    cv::TickMeter tm;
    const int n = 3;
    std::size_t points = 0;
    const cv::Matx44d q = makeReprojectionMatrix(700, 700, 320, 240, 0.16);
    for (int i = 0; i < n; ++i) {
      tm.start();
      points = m640.cloud(l640, r640, q).size();
      tm.stop();
    }
    std::printf("[ timing   ] 640x480 %s: %.1f ms per frame (disparity + cloud, %zu points)\n",
                toString(mode).c_str(), tm.getTimeMilli() / n, points);
  }
}

// A fronto-parallel plane at depth z has the constant disparity d = f * B / z.
TEST(StereoMatcher, ReprojectsAFrontoParallelPlaneToItsDepth) {
  const double f = 700.0, baseline = 0.16, cx = 32.0, cy = 24.0;
  const float disp = 20.0f;  // -> z = 700 * 0.16 / 20 = 5.6 m
  const cv::Mat d(48, 64, CV_32FC1, cv::Scalar(disp));
  StereoParams p;
  p.max_range = 100.0;
  const StereoMatcher m(p);
  const cv::Matx44d q = makeReprojectionMatrix(f, f, cx, cy, baseline);
  const auto pts = m.cloud(d, q);
  ASSERT_EQ(pts.size(), 48u * 64u);
  const double z = f * baseline / disp;
  for (const auto& pt : pts) EXPECT_NEAR(pt.x, z, 1e-5 * z);  // float rounding only
  // Pixel (u, v) = (60, 4) is right of and above the principal point: in stereo_link it lies
  // to the right (y < 0) and up (z > 0), at y = -(u - cx) z / f, z = -(v - cy) z / f.
  const auto& pt = pts[4 * 64 + 60];
  EXPECT_NEAR(pt.y, -(60 - cx) * z / f, 1e-5);
  EXPECT_NEAR(pt.z, -(4 - cy) * z / f, 1e-5);

  // The same Q as OpenCV's own rectification gives for this rig (identity rotation, right
  // camera B to the right, zero-disparity rectification): compare the reprojected points.
  cv::Mat k = (cv::Mat_<double>(3, 3) << f, 0, cx, 0, f, cy, 0, 0, 1);
  cv::Mat r1, r2, p1, p2, q_cv;
  cv::stereoRectify(k, cv::Mat(), k, cv::Mat(), cv::Size(64, 48), cv::Mat::eye(3, 3, CV_64F),
                    cv::Mat(cv::Vec3d(-baseline, 0, 0)), r1, r2, p1, p2, q_cv,
                    cv::CALIB_ZERO_DISPARITY, 0);
  const auto pts_cv = m.cloud(d, cv::Matx44d(q_cv));
  ASSERT_EQ(pts_cv.size(), pts.size());
  for (std::size_t i = 0; i < pts.size(); i += 97) {
    EXPECT_NEAR(pts_cv[i].x, pts[i].x, 1e-4);
    EXPECT_NEAR(pts_cv[i].y, pts[i].y, 1e-4);
    EXPECT_NEAR(pts_cv[i].z, pts[i].z, 1e-4);
  }

  // A principal-point offset between the rectified cameras shifts the disparity:
  // z = f B / (d - (cx_left - cx_right)).
  const auto shifted = m.cloud(d, makeReprojectionMatrix(f, f, cx, cy, baseline, cx - 4.0));
  ASSERT_EQ(shifted.size(), pts.size());
  EXPECT_NEAR(shifted[0].x, f * baseline / (disp - 4.0), 1e-4);
}

TEST(StereoMatcher, OpticalToStereoLink) {
  // x forward = optical z, y left = -optical x, z up = -optical y.
  const cv::Point3f b = opticalToBody({1.0f, 2.0f, 3.0f});
  EXPECT_EQ(b, cv::Point3f(3.0f, -1.0f, -2.0f));
  // The right-handed frame stays right-handed: optical x cross y = z maps to body.
  const cv::Point3f ex = opticalToBody({1, 0, 0}), ey = opticalToBody({0, 1, 0});
  EXPECT_EQ(ex.cross(ey), opticalToBody({0, 0, 1}));
}

TEST(StereoMatcher, DropsInvalidFarAndSubsampledPoints) {
  const double f = 500.0, baseline = 0.1, cx = 31.5, cy = 23.5;
  const cv::Matx44d q = makeReprojectionMatrix(f, f, cx, cy, baseline);
  // Disparity growing with the column: z = 50 / d from 50 m (u = 0, d = 1) down to 0.78 m.
  cv::Mat d(48, 64, CV_32FC1);
  for (int v = 0; v < d.rows; ++v) {
    for (int u = 0; u < d.cols; ++u) d.at<float>(v, u) = 1.0f + u;
  }
  d.at<float>(10, 40) = kNaNf;  // no match
  d.at<float>(11, 40) = -3.0f;  // below min_disparity = 0
  d.at<float>(12, 40) = 0.0f;   // infinitely far
  StereoParams p;
  p.max_range = 5.0;
  const StereoMatcher m(p);
  const auto pts = m.cloud(d, q);
  // Expected count from the geometry: the ray of (u, v) at depth z has range
  // z * sqrt(1 + ((u - cx)^2 + (v - cy)^2) / f^2).
  std::size_t expected = 0;
  for (int v = 0; v < d.rows; ++v) {
    for (int u = 0; u < d.cols; ++u) {
      const float di = d.at<float>(v, u);
      if (!(di > 0)) continue;
      const double z = f * baseline / di;
      const double r = z * std::sqrt(1 + ((u - cx) * (u - cx) + (v - cy) * (v - cy)) / (f * f));
      expected += r <= p.max_range;
    }
  }
  EXPECT_GT(expected, 1000u);
  EXPECT_LT(expected, 48u * 64u - 300u);  // the filter does remove a good part
  EXPECT_EQ(pts.size(), expected);
  for (const auto& pt : pts) EXPECT_LE(std::sqrt(pt.dot(pt)), p.max_range + 1e-4);

  // Subsampling: every 4th row and column of an all-near plane.
  const cv::Mat near(48, 64, CV_32FC1, cv::Scalar(40.0f));
  p.pixel_step = 4;
  EXPECT_EQ(StereoMatcher(p).cloud(near, q).size(), 12u * 16u);
  p.pixel_step = 5;  // rows 0, 5, ..., 45 and columns 0, 5, ..., 60
  EXPECT_EQ(StereoMatcher(p).cloud(near, q).size(), 10u * 13u);
  // No limit at all.
  p.pixel_step = 1;
  p.max_range = std::numeric_limits<double>::infinity();
  EXPECT_EQ(StereoMatcher(p).cloud(d, q).size(), 48u * 64u - 3u);
}

TEST(StereoMatcher, RejectsBadParametersNamingThem) {
  auto make = [](auto change) {
    return [change] {
      StereoParams p;
      change(p);
      StereoMatcher m(p);
    };
  };
  expectError(make([](StereoParams& p) { p.num_disparities = 40; }), "num_disparities", "40");
  expectError(make([](StereoParams& p) { p.num_disparities = 0; }), "num_disparities", "0");
  expectError(make([](StereoParams& p) { p.block_size = 4; }), "block_size", "4");
  expectError(make([](StereoParams& p) { p.block_size = -1; }), "block_size", "-1");
  expectError(make([](StereoParams& p) { p.p1 = -5; }), "P1", "-5");
  expectError(make([](StereoParams& p) { p.p2 = -5; }), "P2", "-5");
  // P2 must exceed P1 (OpenCV's requirement): explicit P2 under the default P1 = 8*1*25 = 200.
  expectError(make([](StereoParams& p) { p.p2 = 150; }), "P2", "150");
  expectError(make([](StereoParams& p) { p.uniqueness_ratio = 101; }), "uniqueness_ratio", "101");
  expectError(make([](StereoParams& p) { p.speckle_window_size = -1; }), "speckle_window_size",
              "-1");
  expectError(make([](StereoParams& p) { p.speckle_range = -2; }), "speckle_range", "-2");
  expectError(make([](StereoParams& p) { p.max_range = 0.0; }), "max_range", "0");
  expectError(make([](StereoParams& p) { p.max_range = std::nan(""); }), "max_range", "nan");
  expectError(make([](StereoParams& p) { p.pixel_step = 0; }), "pixel_step", "0");
  expectError([] { parseSgbmMode("fast"); }, "mode", "fast");
  EXPECT_EQ(parseSgbmMode("3way"), SgbmMode::kThreeWay);
  EXPECT_EQ(parseSgbmMode("HH"), SgbmMode::kHh);
  EXPECT_EQ(parseSgbmMode("SGBM"), SgbmMode::kSgbm);
  expectError([] { makeReprojectionMatrix(700, 700, 320, 240, 0.0); }, "baseline", "0");
  expectError([] { makeReprojectionMatrix(-1, 700, 320, 240, 0.1); }, "fx", "-1");
  // Defaults of the penalties follow OpenCV's advice: 8 / 32 * channels * block_size^2.
  StereoParams p;
  p.block_size = 7;
  EXPECT_EQ(effectiveP1(p, 1), 8 * 49);
  EXPECT_EQ(effectiveP2(p, 3), 32 * 3 * 49);
  // Valid corner cases are accepted.
  p.min_disparity = -16;
  p.disp12_max_diff = -1;
  p.speckle_window_size = 0;
  EXPECT_NO_THROW(StereoMatcher{p});
}

TEST(StereoMatcher, RejectsMismatchedImages) {
  StereoMatcher m(StereoParams{});
  const cv::Mat a(48, 64, CV_8UC1, cv::Scalar(0)), b(48, 80, CV_8UC1, cv::Scalar(0));
  expectError([&] { m.compute(a, b); }, "differ", "80x48");
  const cv::Mat w(48, 64, CV_16UC1, cv::Scalar(0));
  expectError([&] { m.compute(w, w); }, "type", "CV_16UC1");
  expectError([&] { m.compute(cv::Mat(), a); }, "left", "empty");
  // Colour images work and give the same geometry as grey ones (texture from a fixed seed).
  cv::Mat tex(48, 128, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(tex, cv::RNG::UNIFORM, 0, 255);
  // Right view = left shifted 8 px to the left: a scene at constant disparity 8 px.
  const cv::Mat l = tex(cv::Rect(0, 0, 96, 48)).clone(), r = tex(cv::Rect(8, 0, 96, 48)).clone();
  cv::Mat lc, rc;
  cv::cvtColor(l, lc, cv::COLOR_GRAY2BGR);
  cv::cvtColor(r, rc, cv::COLOR_GRAY2BGR);
  StereoParams p;
  p.num_disparities = 16;
  StereoMatcher mc(p);
  auto check = [&mc](const cv::Mat& lft, const cv::Mat& rgt) {
    const cv::Mat d = mc.compute(lft, rgt);
    // Inside the matchable area (u >= 16, away from the borders) the disparity is 8 px
    // within SGBM's sub-pixel interpolation error (well under 0.5 px on pure texture).
    const cv::Mat inner = d(cv::Rect(24, 8, 64, 32));
    int good = 0;
    for (int v = 0; v < inner.rows; ++v) {
      for (int u = 0; u < inner.cols; ++u) good += std::abs(inner.at<float>(v, u) - 8.0f) < 0.5f;
    }
    EXPECT_GT(good, inner.rows * inner.cols * 95 / 100) << lft.channels() << " channels";
  };
  check(l, r);
  check(lc, rc);
}

}  // namespace
}  // namespace orchard_drivers
