// SICK LMS-200 model (sensors.hpp): a 180 deg horizontal fan in the mount frame, ray cast
// in the World from the mount at the true pose, Gaussian range noise, millimetre codes as
// the scanner sends them in its 8 m / mm mode.
#include <Eigen/Geometry>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "orchard_sim/sensors.hpp"
#include "sensor_util.hpp"

namespace orchard_sim {

namespace {

// Largest valid distance code in the 8 m / mm mode; 8183 and up are status codes.
constexpr std::uint16_t kLms200MaxValidMm = 8182;

void require(bool ok, const std::string& field, double value, const std::string& what) {
  detail::requireParam("LaserParams", ok, field, value, what);
}

using detail::mountRotation;

}  // namespace

LaserScanData simulateLaser(const World& world, const TractorState& truth, const LaserParams& p,
                            const Scenario& scenario, Rng& rng) {
  // The LMS-200 scans 180 deg at 1 deg or (interlaced) 0.5 deg.
  require(std::abs(p.resolution_deg - 0.5) < 1e-9 || std::abs(p.resolution_deg - 1.0) < 1e-9,
          "resolution_deg", p.resolution_deg, "the LMS-200 scans 180 deg at 0.5 or 1.0 deg");
  require(p.rate > 0.0, "rate", p.rate, "must be > 0");
  require(p.max_range > 0.0 && p.max_range <= kLms200MaxValidMm / 1000.0, "max_range", p.max_range,
          "must be in (0, 8.182] m (8 m / mm mode)");
  require(p.range_sigma >= 0.0, "range_sigma", p.range_sigma, "must be >= 0");

  const int n = static_cast<int>(std::lround(180.0 / p.resolution_deg)) + 1;
  LaserScanData scan;
  scan.stamp = truth.t;
  scan.angle_min = -M_PI / 2.0;
  scan.angle_increment = p.resolution_deg * M_PI / 180.0;
  scan.scan_time = 1.0 / p.rate;
  scan.ranges.assign(n, std::numeric_limits<float>::infinity());
  scan.raw_mm.assign(n, kLms200NoReturnMm);

  // Blackout: the scanner runs but sees nothing (all "no return"). A dropout (no message
  // at all) is the caller's business; the scan is computed as usual then.
  const FaultSpec* fault = activeFault(scenario, "laser", truth.t);
  if (fault != nullptr && fault->type == "blackout") return scan;

  const Eigen::Matrix3d base =
      Eigen::AngleAxisd(truth.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d base_origin(truth.x, truth.y, world.groundHeight(Point2(truth.x, truth.y)));
  const Eigen::Vector3d origin = base_origin + base * p.mount.xyz;
  const Eigen::Matrix3d rot = base * mountRotation(p.mount);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const double a = scan.angle_min + i * scan.angle_increment;
    const Eigen::Vector3d dir = rot * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    const Hit hit = world.castRay(origin, dir, p.max_range, rng);
    if (hit.kind == HitKind::kNone) continue;
    const double r = std::max(0.0, hit.range + p.range_sigma * noise(rng));
    if (r > p.max_range) continue;  // the noisy echo is beyond range: no return
    const auto mm = static_cast<std::uint16_t>(std::lround(r * 1000.0));
    scan.raw_mm[i] = mm;
    scan.ranges[i] = static_cast<float>(mm * 1e-3);
  }
  return scan;
}

}  // namespace orchard_sim
