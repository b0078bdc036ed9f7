// Stereo camera model: points of known surfaces against analytic ray intersections within
// the stereo depth-noise model sigma_z = z^2 * sigma_d / (f * B), its z^2 growth, faults,
// determinism.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <iostream>
#include <string>

#include "orchard_sim/sensors.hpp"

using orchard_map::OrchardMap;
using orchard_sim::ActorSpec;
using orchard_sim::FaultSpec;
using orchard_sim::PointCloudData;
using orchard_sim::Rng;
using orchard_sim::Scenario;
using orchard_sim::simulateStereo;
using orchard_sim::StereoParams;
using orchard_sim::TractorState;
using orchard_sim::World;

namespace {

const std::string kOpenMap =
    "name: test\n"
    "datum: {utm_zone: 32, hemisphere: N, easting: 700000.0, northing: 6170000.0}\n"
    "rows:\n"
    "  - {id: far, start: [500.0, 500.0], end: [500.0, 501.0], tree_spacing: 2.0,"
    " trunk_radius: 0.1, canopy_radius: 0.5, canopy_height: [0.5, 2.0]}\n";

TractorState origin(double t = 0.0) {
  TractorState s;
  s.t = t;
  return s;
}

// Camera rotation stereo_link -> map for a tractor at the origin with yaw 0 (REP-103: a
// positive pitch about y tilts x down).
// The tests count points and fit statistics on a finer raster than the default 80 x 60.
StereoParams fineRaster() {
  StereoParams p;
  p.width = 160;
  p.height = 120;
  return p;
}

Eigen::Matrix3d cameraRotation(const StereoParams& p) {
  return Eigen::AngleAxisd(p.mount.pitch, Eigen::Vector3d::UnitY()).toRotationMatrix();
}

double depthSigma(const StereoParams& p, double z) {
  return z * z * p.disparity_sigma_px / (p.focal_px * p.baseline);
}

// True forward depth (stereo_link x) of the surface along the ray of a point on flat ground
// z = 0, the camera at the mount height: range = h / (-dir_z).
double groundDepth(const StereoParams& p, const Eigen::Vector3f& pt) {
  const Eigen::Vector3d dc = pt.cast<double>().normalized();
  const Eigen::Vector3d dw = cameraRotation(p) * dc;
  return p.mount.xyz.z() / -dw.z() * dc.x();
}

}  // namespace

TEST(Stereo, FlatGroundPointsLieOnThePlaneWithinTheDepthNoise) {
  const auto map = OrchardMap::loadString(kOpenMap, "test");
  World world(map, Scenario{});
  StereoParams p = fineRaster();
  Rng rng(1);
  const auto cloud = simulateStereo(world, origin(3.0), p, Scenario{}, rng);
  EXPECT_DOUBLE_EQ(cloud.stamp, 3.0);
  // Rays reaching the ground within max_range: depression below asin(1.6 / 15) below the
  // horizon. Camera pitched 20 deg down with +-26 deg vertical fov: the lower ~100 of 120 rows.
  const int n = static_cast<int>(cloud.points.size());
  EXPECT_GT(n, 160 * 80);
  EXPECT_LT(n, 160 * 100);
  double chi2 = 0.0, max_norm = 0.0;
  double axis_best = 1.0, axis_depth = 0.0, axis_true = 0.0;
  for (const auto& pt : cloud.points) {
    ASSERT_GT(pt.x(), 0.0f);  // ahead of the camera
    const double z_true = groundDepth(p, pt);
    ASSERT_LE(z_true, p.max_range + 1e-6);
    const double e = (pt.x() - z_true) / depthSigma(p, z_true);
    chi2 += e * e;
    max_norm = std::max(max_norm, std::abs(e));
    const double off_axis = std::hypot(pt.y(), pt.z()) / pt.x();
    if (off_axis < axis_best) {
      axis_best = off_axis;
      axis_depth = pt.x();
      axis_true = z_true;
    }
  }
  // Normalised errors: unit variance (chi^2 / n = 1 within 4 sd of its estimate, sqrt(2/n))
  // and no outlier beyond 6 sigma among ~15000 points.
  EXPECT_NEAR(chi2 / n, 1.0, 4.0 * std::sqrt(2.0 / n));
  EXPECT_LT(max_norm, 6.0);
  // The optical axis meets the ground at h / sin(pitch) = 4.68 m (depth 4.68 m).
  const double axis_expected = p.mount.xyz.z() / std::sin(p.mount.pitch);
  EXPECT_LT(axis_best, 0.01);
  // The nearest pixel ray is off by axis_best; the ground range changes by
  // h cos / sin^2 = 12.8 m/rad there.
  EXPECT_NEAR(axis_true, axis_expected, 13.0 * axis_best);
  EXPECT_NEAR(axis_depth, axis_expected, 5.0 * depthSigma(p, axis_expected) + 13.0 * axis_best);
}

TEST(Stereo, DepthSpreadGrowsWithTheSquareOfTheDepth) {
  const auto map = OrchardMap::loadString(kOpenMap, "test");
  World world(map, Scenario{});
  StereoParams p = fineRaster();
  Rng rng(2);
  // Errors of ground points with true depth near 5 m and near 10 m over several frames.
  std::vector<double> e5, e10;
  double var5 = 0.0, var10 = 0.0;  // model variances, averaged over the bins
  for (int f = 0; f < 12; ++f) {
    const auto cloud = simulateStereo(world, origin(0.1 * f), p, Scenario{}, rng);
    for (const auto& pt : cloud.points) {
      const double z = groundDepth(p, pt);
      if (std::abs(z - 5.0) < 0.15) {
        e5.push_back(pt.x() - z);
        var5 += std::pow(depthSigma(p, z), 2);
      } else if (std::abs(z - 10.0) < 0.3) {
        e10.push_back(pt.x() - z);
        var10 += std::pow(depthSigma(p, z), 2);
      }
    }
  }
  ASSERT_GT(e5.size(), 500u);
  ASSERT_GT(e10.size(), 500u);
  auto rms = [](const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x * x;
    return std::sqrt(s / v.size());
  };
  const double measured = rms(e10) / rms(e5);
  const double expected = std::sqrt((var10 / e10.size()) / (var5 / e5.size()));  // ~4
  EXPECT_NEAR(expected, 4.0, 0.2);  // the bins are +-3 % wide around 5 and 10 m
  // Relative standard error of an rms over n normal samples: 1 / sqrt(2 n); 4 sigma combined.
  const double rel = std::sqrt(1.0 / (2.0 * e5.size()) + 1.0 / (2.0 * e10.size()));
  EXPECT_NEAR(measured, expected, 4.0 * rel * expected);
  std::cout << "[ info ] depth rms at 5 m " << rms(e5) << " m, at 10 m " << rms(e10) << " m, ratio "
            << measured << " (model " << expected << ")" << std::endl;
}

TEST(Stereo, ABoxAheadShowsAtItsFrontFace) {
  // A 2 m high (above the 1.6 m camera, so its top is not seen), 2 m wide box whose front
  // face is 3.75 m ahead of the camera.
  StereoParams p = fineRaster();
  Scenario s;
  ActorSpec box;
  box.type = ActorSpec::Type::kBox;
  box.position = {p.mount.xyz.x() + 4.0, 0.0};
  box.size = {0.5, 2.0, 2.0};
  s.actors.push_back(box);
  World world(OrchardMap::loadString(kOpenMap, "test"), s);
  Rng rng(3);
  const auto cloud = simulateStereo(world, origin(), p, s, rng);
  const double face = 3.75;
  int on_box = 0;
  double chi2 = 0.0;
  for (const auto& pt : cloud.points) {
    const Eigen::Vector3d dc = pt.cast<double>().normalized();
    const Eigen::Vector3d dw = cameraRotation(p) * dc;
    double range = dw.z() < 0.0 ? p.mount.xyz.z() / -dw.z() : 1e9;  // ground
    if (dw.x() > 0.0) {
      const double r = face / dw.x();
      const Eigen::Vector3d q = p.mount.xyz + r * dw - Eigen::Vector3d(p.mount.xyz.x(), 0, 0);
      if (std::abs(q.y()) <= 1.0 && q.z() >= 0.0 && q.z() <= 2.0 && r < range) {
        range = r;
        ++on_box;
      }
    }
    const double z_true = range * dc.x();
    const double e = (pt.x() - z_true) / depthSigma(p, z_true);
    ASSERT_LT(std::abs(e), 6.0) << pt.transpose();
    chi2 += e * e;
  }
  // The face spans about 2 * atan(1 / 3.75) = 30 deg of the 70 deg fov: >= 25 % of columns.
  EXPECT_GT(on_box, 40 * 30);
  EXPECT_NEAR(chi2 / cloud.points.size(), 1.0, 4.0 * std::sqrt(2.0 / cloud.points.size()));
}

TEST(Stereo, CloudIsInTheCameraFrameWhereverTheTractorStands) {
  // On flat open ground the scene seen from any pose is the same, so with the same seed a
  // moved and turned tractor gets the same cloud in stereo_link (up to float rounding).
  World world(OrchardMap::loadString(kOpenMap, "test"), Scenario{});
  StereoParams p = fineRaster();
  TractorState moved = origin();
  moved.x = 3.0;
  moved.y = -2.0;
  moved.yaw = 1.0;
  Rng a(7), b(7);
  const auto c0 = simulateStereo(world, origin(), p, Scenario{}, a);
  const auto c1 = simulateStereo(world, moved, p, Scenario{}, b);
  ASSERT_EQ(c0.points.size(), c1.points.size());
  for (std::size_t i = 0; i < c0.points.size(); ++i) {
    ASSERT_LT((c0.points[i] - c1.points[i]).norm(), 1e-4f) << i;
  }
}

TEST(Stereo, BlackoutGivesEmptyCloudsDropoutDoesNot) {
  World world(OrchardMap::loadString(kOpenMap, "test"), Scenario{});
  Scenario s;
  s.faults.push_back(FaultSpec{"stereo", "blackout", 10.0, 2.0, {}});
  s.faults.push_back(FaultSpec{"stereo", "dropout", 20.0, 2.0, {}});
  StereoParams p = fineRaster();
  Rng rng(4);
  const auto dark = simulateStereo(world, origin(11.0), p, s, rng);
  EXPECT_TRUE(dark.points.empty());
  EXPECT_DOUBLE_EQ(dark.stamp, 11.0);
  EXPECT_GT(simulateStereo(world, origin(12.0), p, s, rng).points.size(), 10000u);
  EXPECT_GT(simulateStereo(world, origin(21.0), p, s, rng).points.size(), 10000u);
}

TEST(Stereo, SameSeedSameCloudAndCostOnTheDefaultMap) {
  const auto map =
      OrchardMap::loadFile(std::string(ORCHARD_REPO_DIR) + "/maps/default_orchard.yaml");
  World world(map, Scenario{});
  StereoParams p = fineRaster();
  TractorState truth = origin();
  truth.x = 2.25;  // in the lane between d01 and d02, heading north
  truth.y = 20.0;
  truth.yaw = M_PI / 2;
  Rng a(5), b(5), c(6);
  const auto ca = simulateStereo(world, truth, p, Scenario{}, a);
  const auto cb = simulateStereo(world, truth, p, Scenario{}, b);
  const auto cc = simulateStereo(world, truth, p, Scenario{}, c);
  ASSERT_EQ(ca.points.size(), cb.points.size());
  for (std::size_t i = 0; i < ca.points.size(); ++i) ASSERT_EQ(ca.points[i], cb.points[i]) << i;
  EXPECT_FALSE(ca.points.size() == cc.points.size() &&
               std::equal(ca.points.begin(), ca.points.end(), cc.points.begin()));

  // For information only (not a test): cost per frame.
  const int n = 20;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) simulateStereo(world, truth, p, Scenario{}, a);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / n;
  std::cout << "[ info ] stereo frame (" << p.width << "x" << p.height
            << " rays, dense block): " << ms << " ms per frame, " << ca.points.size() << " points"
            << std::endl;
}
