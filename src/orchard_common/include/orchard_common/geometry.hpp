// Small planar geometry used across the stack (polygons, segments, angles).
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace orchard_common {

using Point2 = Eigen::Vector2d;
using Polygon2 = std::vector<Point2>;  ///< vertices, not closed (last != first)

/// Wraps an angle to (-pi, pi].
double wrapAngle(double a);

/// Signed area (counter-clockwise positive).
double signedArea(const Polygon2& poly);

/// Point in polygon (boundary counts as inside), Boost.Geometry.
bool contains(const Polygon2& poly, const Point2& p);

/// Distance from p to the polygon's area: 0 inside or on the boundary (Boost.Geometry).
double distanceToPolygon(const Polygon2& poly, const Point2& p);

/// Empty if the polygon is a valid simple polygon, otherwise why not (Boost.Geometry is_valid).
std::string polygonProblem(const Polygon2& poly);

/// Triangulates a simple polygon by ear clipping; returns index triples into `poly`.
std::vector<std::array<int, 3>> triangulate(const Polygon2& poly);

/// Distance from p to the segment [a, b].
double distanceToSegment(const Point2& p, const Point2& a, const Point2& b);

/// Axis-aligned bounds.
struct Bounds2 {
  Point2 min{0.0, 0.0};
  Point2 max{0.0, 0.0};
  bool valid = false;
  void extend(const Point2& p);
};

}  // namespace orchard_common
