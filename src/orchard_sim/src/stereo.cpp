// Stereo camera model (sensors.hpp): width x height rays over the field of view from the
// mount at the true pose; every ray that hits within max_range gives a 3D point in
// stereo_link (x forward, y left, z up) with the stereo depth noise along the ray,
// sigma_z = z^2 * disparity_sigma_px / (focal_px * baseline).
#include <Eigen/Geometry>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "orchard_sim/sensors.hpp"
#include "sensor_util.hpp"

namespace orchard_sim {

namespace {

void require(bool ok, const std::string& field, double value, const std::string& what) {
  detail::requireParam("StereoParams", ok, field, value, what);
}

using detail::mountRotation;

}  // namespace

PointCloudData simulateStereo(const World& world, const TractorState& truth, const StereoParams& p,
                              const Scenario& scenario, Rng& rng) {
  require(p.width > 0, "width", p.width, "must be > 0");
  require(p.height > 0, "height", p.height, "must be > 0");
  require(p.hfov_deg > 0.0 && p.hfov_deg < 180.0, "hfov_deg", p.hfov_deg, "must be in (0, 180)");
  require(p.vfov_deg > 0.0 && p.vfov_deg < 180.0, "vfov_deg", p.vfov_deg, "must be in (0, 180)");
  require(p.focal_px > 0.0, "focal_px", p.focal_px, "must be > 0");
  require(p.baseline > 0.0, "baseline", p.baseline, "must be > 0");
  require(p.disparity_sigma_px >= 0.0, "disparity_sigma_px", p.disparity_sigma_px, "must be >= 0");
  require(p.max_range > 0.0, "max_range", p.max_range, "must be > 0");

  PointCloudData cloud;
  cloud.stamp = truth.t;
  const FaultSpec* fault = activeFault(scenario, "stereo", truth.t);
  if (fault != nullptr && fault->type == "blackout") return cloud;

  const Eigen::Matrix3d base =
      Eigen::AngleAxisd(truth.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d base_origin(truth.x, truth.y, world.groundHeight(Point2(truth.x, truth.y)));
  const Eigen::Vector3d origin = base_origin + base * p.mount.xyz;
  const Eigen::Matrix3d rot = base * mountRotation(p.mount);  // stereo_link -> map

  // Pinhole rays through the pixel centres; column 0 is the left (+y), row 0 the top (+z).
  const double tx = std::tan(0.5 * p.hfov_deg * M_PI / 180.0);
  const double ty = std::tan(0.5 * p.vfov_deg * M_PI / 180.0);
  const double k = p.disparity_sigma_px / (p.focal_px * p.baseline);  // sigma_z / z^2, 1/m
  std::normal_distribution<double> noise(0.0, 1.0);
  cloud.points.reserve(static_cast<std::size_t>(p.width) * p.height);
  for (int v = 0; v < p.height; ++v) {
    const double yn = ty * (1.0 - 2.0 * (v + 0.5) / p.height);
    for (int u = 0; u < p.width; ++u) {
      const double xn = tx * (1.0 - 2.0 * (u + 0.5) / p.width);
      const Eigen::Vector3d dc = Eigen::Vector3d(1.0, xn, yn).normalized();
      const Hit hit = world.castRay(origin, rot * dc, p.max_range, rng);
      if (hit.kind == HitKind::kNone) continue;
      const double z = hit.range * dc.x();  // depth along the optical axis
      const double zn = z + k * z * z * noise(rng);
      if (!(zn > 0.0)) continue;  // a disparity beyond infinity: no point
      cloud.points.push_back((dc * (zn / dc.x())).cast<float>());
    }
  }
  return cloud;
}

}  // namespace orchard_sim
