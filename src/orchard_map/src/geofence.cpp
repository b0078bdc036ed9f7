#include "orchard_map/geofence.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "orchard_map/orchard_map.hpp"

namespace orchard_map {

Geofence::Geofence(const OrchardMap& map, double margin) : margin_(margin) {
  if (!std::isfinite(margin) || margin < 0.0)
    throw std::invalid_argument("geofence margin " + std::to_string(margin) +
                                " m: must be a finite number >= 0");
  for (const Zone& z : map.zones()) {
    zones_.push_back(z.polygon);
    orchard_common::Bounds2 b;
    for (const auto& p : z.polygon) b.extend(p);
    bounds_.push_back(b);
  }
  if (zones_.empty())
    throw std::invalid_argument("map '" + map.source() +
                                "' has no zones: the geofence needs the working area's zones");
}

double Geofence::outside(const orchard_common::Point2& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < zones_.size(); ++i) {
    // Bounding-box distance is a lower bound: skip zones that cannot be nearer.
    const auto& b = bounds_[i];
    const double dx = std::max({b.min.x() - p.x(), 0.0, p.x() - b.max.x()});
    const double dy = std::max({b.min.y() - p.y(), 0.0, p.y() - b.max.y()});
    if (std::hypot(dx, dy) >= best) continue;
    best = std::min(best, orchard_common::distanceToPolygon(zones_[i], p));
    if (best <= margin_) return 0.0;
  }
  return std::max(0.0, best - margin_);
}

}  // namespace orchard_map
