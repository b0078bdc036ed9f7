// The working area a tractor may be in: the map's zones (headlands, tree blocks, mapped roads
// and fields) grown by a margin. The planner keeps every path inside it and the watchdog stops
// the tractor when the estimated pose leaves it (README "Geofence").
#pragma once

#include <vector>

#include "orchard_common/geometry.hpp"

namespace orchard_map {

class OrchardMap;

class Geofence {
 public:
  /// Throws std::invalid_argument when the margin is negative or not finite, or the map has no
  /// zones (nothing to fence).
  Geofence(const OrchardMap& map, double margin);

  /// 0 inside the working area, else the distance (m) beyond its edge.
  double outside(const orchard_common::Point2& p) const;
  bool contains(const orchard_common::Point2& p) const { return outside(p) <= 0.0; }
  double margin() const { return margin_; }

 private:
  std::vector<orchard_common::Polygon2> zones_;
  std::vector<orchard_common::Bounds2> bounds_;
  double margin_ = 0.0;
};

}  // namespace orchard_map
