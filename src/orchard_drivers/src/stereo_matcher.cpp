#include "orchard_drivers/stereo_matcher.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace orchard_drivers {

namespace {

[[noreturn]] void bad(const std::string& name, const std::string& value, const std::string& why) {
  throw std::invalid_argument("stereo parameter " + name + " = " + value + ": " + why);
}

std::string str(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

int cvMode(SgbmMode m) {
  switch (m) {
    case SgbmMode::kSgbm:
      return cv::StereoSGBM::MODE_SGBM;
    case SgbmMode::kHh:
      return cv::StereoSGBM::MODE_HH;
    case SgbmMode::kThreeWay:
      return cv::StereoSGBM::MODE_SGBM_3WAY;
  }
  return cv::StereoSGBM::MODE_SGBM;
}

std::string describe(const cv::Mat& m) {
  std::ostringstream s;
  s << m.cols << "x" << m.rows << " type " << cv::typeToString(m.type());
  return s.str();
}

}  // namespace

SgbmMode parseSgbmMode(const std::string& text) {
  std::string t = text;
  std::transform(t.begin(), t.end(), t.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  if (t == "SGBM") return SgbmMode::kSgbm;
  if (t == "HH") return SgbmMode::kHh;
  if (t == "3WAY") return SgbmMode::kThreeWay;
  bad("mode", "'" + text + "'", "not one of SGBM, HH, 3WAY");
}

std::string toString(SgbmMode mode) {
  switch (mode) {
    case SgbmMode::kSgbm:
      return "SGBM";
    case SgbmMode::kHh:
      return "HH";
    case SgbmMode::kThreeWay:
      return "3WAY";
  }
  return "?";
}

int effectiveP1(const StereoParams& p, int channels) {
  return p.p1 != 0 ? p.p1 : 8 * channels * p.block_size * p.block_size;
}

int effectiveP2(const StereoParams& p, int channels) {
  return p.p2 != 0 ? p.p2 : 32 * channels * p.block_size * p.block_size;
}

namespace {

void checkPenalties(const StereoParams& p, int channels) {
  const int p1 = effectiveP1(p, channels), p2 = effectiveP2(p, channels);
  if (p2 <= p1) {
    bad("P2", std::to_string(p2),
        "must be greater than P1 = " + std::to_string(p1) + " (for " + std::to_string(channels) +
            "-channel images)");
  }
}

}  // namespace

void validate(const StereoParams& p) {
  if (p.num_disparities <= 0 || p.num_disparities % 16 != 0) {
    bad("num_disparities", std::to_string(p.num_disparities), "must be a positive multiple of 16");
  }
  if (p.block_size < 1 || p.block_size % 2 == 0) {
    bad("block_size", std::to_string(p.block_size), "must be odd and >= 1");
  }
  if (p.p1 < 0) bad("P1", std::to_string(p.p1), "must be >= 0 (0 = 8*channels*block_size^2)");
  if (p.p2 < 0) bad("P2", std::to_string(p.p2), "must be >= 0 (0 = 32*channels*block_size^2)");
  checkPenalties(p, 1);
  if (p.uniqueness_ratio < 0 || p.uniqueness_ratio > 100) {
    bad("uniqueness_ratio", std::to_string(p.uniqueness_ratio), "must be in 0..100 [%]");
  }
  if (p.speckle_window_size < 0) {
    bad("speckle_window_size", std::to_string(p.speckle_window_size),
        "must be >= 0 (0 = no speckle filter)");
  }
  if (p.speckle_range < 0) bad("speckle_range", std::to_string(p.speckle_range), "must be >= 0");
  if (std::isnan(p.max_range) || p.max_range <= 0.0) {
    bad("max_range", str(p.max_range), "must be > 0 [m] (inf = no limit)");
  }
  if (p.pixel_step < 1) bad("pixel_step", std::to_string(p.pixel_step), "must be >= 1");
}

cv::Matx44d makeReprojectionMatrix(double fx, double fy, double cx, double cy, double baseline,
                                   double cx_right) {
  if (!(std::isfinite(fx) && fx > 0)) bad("fx", str(fx), "must be > 0 [px]");
  if (!(std::isfinite(fy) && fy > 0)) bad("fy", str(fy), "must be > 0 [px]");
  if (!std::isfinite(cx)) bad("cx", str(cx), "must be finite");
  if (!std::isfinite(cy)) bad("cy", str(cy), "must be finite");
  if (!std::isfinite(cx_right)) bad("cx_right", str(cx_right), "must be finite");
  if (!(std::isfinite(baseline) && baseline > 0)) {
    bad("baseline", str(baseline), "must be > 0 [m] (right camera right of the left one)");
  }
  // image_geometry::StereoCameraModel::updateQ with its Tx = -baseline.
  const double tx = -baseline;
  cv::Matx44d q = cv::Matx44d::zeros();
  q(0, 0) = fy * tx;
  q(0, 3) = -fy * cx * tx;
  q(1, 1) = fx * tx;
  q(1, 3) = -fx * cy * tx;
  q(2, 3) = fx * fy * tx;
  q(3, 2) = -fy;
  q(3, 3) = fy * (cx - cx_right);
  return q;
}

bool withinRange(const cv::Point3f& p, double max_range) {
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  const double r2 = static_cast<double>(p.x) * p.x + static_cast<double>(p.y) * p.y +
                    static_cast<double>(p.z) * p.z;
  return r2 <= max_range * max_range;
}

StereoMatcher::StereoMatcher(const StereoParams& params) : params_(params) {
  validate(params_);
  sgbm_ = cv::StereoSGBM::create(
      params_.min_disparity, params_.num_disparities, params_.block_size, effectiveP1(params_, 1),
      effectiveP2(params_, 1), params_.disp12_max_diff, 0, params_.uniqueness_ratio,
      params_.speckle_window_size, params_.speckle_range, cvMode(params_.mode));
}

cv::Mat StereoMatcher::compute(const cv::Mat& left, const cv::Mat& right) {
  if (left.empty() || right.empty()) {
    throw std::invalid_argument("stereo images: " + std::string(left.empty() ? "left" : "right") +
                                " image is empty");
  }
  if (left.size() != right.size() || left.type() != right.type()) {
    throw std::invalid_argument("stereo images differ: left " + describe(left) + ", right " +
                                describe(right));
  }
  if (left.type() != CV_8UC1 && left.type() != CV_8UC3) {
    throw std::invalid_argument("stereo images: type " + cv::typeToString(left.type()) +
                                " is not CV_8UC1 or CV_8UC3");
  }
  const int cn = left.channels();
  checkPenalties(params_, cn);
  sgbm_->setP1(effectiveP1(params_, cn));
  sgbm_->setP2(effectiveP2(params_, cn));
  cv::Mat raw;
  sgbm_->compute(left, right, raw);  // CV_16S, disparity * 16, (min_disparity - 1) * 16 = none
  cv::Mat disparity;
  raw.convertTo(disparity, CV_32F, 1.0 / cv::StereoMatcher::DISP_SCALE);
  disparity.setTo(std::numeric_limits<float>::quiet_NaN(),
                  raw < params_.min_disparity * cv::StereoMatcher::DISP_SCALE);
  return disparity;
}

std::vector<cv::Point3f> StereoMatcher::cloud(const cv::Mat& disparity,
                                              const cv::Matx44d& q) const {
  if (disparity.empty()) return {};
  if (disparity.type() != CV_32FC1) {
    throw std::invalid_argument("disparity image: type " + cv::typeToString(disparity.type()) +
                                " is not CV_32FC1");
  }
  cv::Mat xyz;  // CV_32FC3, optical frame
  cv::reprojectImageTo3D(disparity, xyz, q, false, CV_32F);
  const auto min_d = static_cast<float>(params_.min_disparity);
  const int step = params_.pixel_step;
  std::vector<cv::Point3f> out;
  out.reserve(static_cast<std::size_t>((disparity.rows / step + 1) * (disparity.cols / step + 1)));
  for (int v = 0; v < disparity.rows; v += step) {
    const auto* d = disparity.ptr<float>(v);
    const auto* p = xyz.ptr<cv::Point3f>(v);
    for (int u = 0; u < disparity.cols; u += step) {
      if (!(d[u] >= min_d)) continue;  // NaN or below the searched range
      if (!(p[u].z > 0.0f)) continue;  // behind the camera, or NaN
      if (!withinRange(p[u], params_.max_range)) continue;
      out.push_back(opticalToBody(p[u]));
    }
  }
  return out;
}

}  // namespace orchard_drivers
