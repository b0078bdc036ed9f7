// Stereo point clouds from a rectified pair with OpenCV's semi-global block matching
// (cv::StereoSGBM), ROS-free.
//
// compute() gives a float disparity image in pixels (NaN where SGBM found no match);
// cloud() reprojects it with the 4x4 matrix Q (cv::reprojectImageTo3D) into the camera optical
// frame (x right, y down, z forward) and converts every kept point to the body frame
// stereo_link (x forward = optical z, y left = -optical x, z up = -optical y). Points are
// kept when their disparity is valid, their depth is positive and finite and their distance
// from the camera is at most max_range; pixel_step > 1 samples every pixel_step-th pixel in
// both directions to bound the size of the cloud.
#pragma once

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace orchard_drivers {

/// cv::StereoSGBM's modes: 5-direction SGBM, full 8-direction (HH, memory hungry), 3-way.
enum class SgbmMode { kSgbm, kHh, kThreeWay };

/// "SGBM", "HH" or "3WAY" (case-insensitive); std::invalid_argument naming the value otherwise.
SgbmMode parseSgbmMode(const std::string& text);
std::string toString(SgbmMode mode);

struct StereoParams {
  int min_disparity = 0;     ///< smallest disparity searched [px], may be negative
  int num_disparities = 64;  ///< search range [px], positive multiple of 16
  int block_size = 5;        ///< matched block side [px], odd, >= 1 (usually 3..11)
  int p1 = 0;  ///< smoothness penalty for +-1 disparity changes; 0 = 8 * channels * bs^2
  int p2 = 0;  ///< penalty for larger changes, > P1; 0 = 32 * channels * bs^2
  int uniqueness_ratio = 10;      ///< margin [%] of the best cost over the second best, 0..100
  int speckle_window_size = 100;  ///< largest speckle region [px] removed, 0 = no filtering
  int speckle_range = 2;          ///< disparity variation [px] within a connected region, >= 0
  int disp12_max_diff = 1;        ///< left-right check tolerance [px], negative = no check
  SgbmMode mode = SgbmMode::kSgbm;
  double max_range = 10.0;  ///< points farther from the camera [m] are dropped (> 0, may be inf)
  int pixel_step = 1;       ///< use every pixel_step-th row and column (>= 1)
};

/// Throws std::invalid_argument naming the first bad parameter and its value.
void validate(const StereoParams& params);

/// Effective penalties for images with `channels` channels (the defaults above when 0).
int effectiveP1(const StereoParams& params, int channels);
int effectiveP2(const StereoParams& params, int channels);

/// Q like image_geometry::StereoCameraModel's: for a pixel (u, v) of the left rectified image
/// with disparity d, Q * (u, v, d, 1)^T = (X, Y, Z, W) and the point is (X, Y, Z) / W in the
/// left optical frame, Z = fx * baseline / (d - (cx_left - cx_right)).
/// baseline [m] > 0 (right camera to the right of the left one); throws otherwise.
cv::Matx44d makeReprojectionMatrix(double fx, double fy, double cx, double cy, double baseline,
                                   double cx_right);
inline cv::Matx44d makeReprojectionMatrix(double fx, double fy, double cx, double cy,
                                          double baseline) {
  return makeReprojectionMatrix(fx, fy, cx, cy, baseline, cx);
}

/// Optical frame (x right, y down, z forward) to stereo_link (x forward, y left, z up).
inline cv::Point3f opticalToBody(const cv::Point3f& p) { return {p.z, -p.x, -p.y}; }

/// Finite and at most max_range [m] from the origin.
bool withinRange(const cv::Point3f& p, double max_range);

class StereoMatcher {
 public:
  /// Validates the parameters (std::invalid_argument naming the parameter and value).
  explicit StereoMatcher(const StereoParams& params);

  const StereoParams& params() const { return params_; }

  /// Disparity of the left image [px] as CV_32FC1, NaN where there is none. The images must
  /// be rectified, of equal size and type, CV_8UC1 or CV_8UC3 (std::invalid_argument else).
  cv::Mat compute(const cv::Mat& left, const cv::Mat& right);

  /// Points in stereo_link from a disparity image (CV_32FC1, NaN or < min_disparity =
  /// invalid), filtered by validity and max_range, sampled with pixel_step.
  std::vector<cv::Point3f> cloud(const cv::Mat& disparity, const cv::Matx44d& q) const;

  /// compute() then cloud().
  std::vector<cv::Point3f> cloud(const cv::Mat& left, const cv::Mat& right, const cv::Matx44d& q) {
    return cloud(compute(left, right), q);
  }

 private:
  StereoParams params_;
  cv::Ptr<cv::StereoSGBM> sgbm_;
};

}  // namespace orchard_drivers
