// Shared by the sensor models (internal header): parameter checks that name the field and
// value, and the rotation of a sensor mount into base_link.
#pragma once

#include <Eigen/Geometry>
#include <sstream>
#include <stdexcept>
#include <string>

#include "orchard_sim/sensors.hpp"

namespace orchard_sim {
namespace detail {

/// Throws std::invalid_argument "<owner>.<field> = <value>: <what>" unless ok.
inline void requireParam(const char* owner, bool ok, const std::string& field, double value,
                         const std::string& what) {
  if (ok) return;
  std::ostringstream s;
  s << owner << "." << field << " = " << value << ": " << what;
  throw std::invalid_argument(s.str());
}

/// Rotation of a mount (roll, pitch, yaw; REP-103, pitch > 0 tilts x down) into base_link.
inline Eigen::Matrix3d mountRotation(const Mount& m) {
  return (Eigen::AngleAxisd(m.yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(m.pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(m.roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace detail
}  // namespace orchard_sim
