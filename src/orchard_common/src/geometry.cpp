#include "orchard_common/geometry.hpp"

#include <boost/geometry.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace orchard_common {

namespace bg = boost::geometry;
using BgPoint = bg::model::d2::point_xy<double>;
using BgPolygon = bg::model::polygon<BgPoint, false /*ccw*/, true /*closed*/>;

namespace {
BgPolygon toBoost(const Polygon2& poly) {
  BgPolygon out;
  for (const auto& p : poly) bg::append(out.outer(), BgPoint(p.x(), p.y()));
  if (!poly.empty()) bg::append(out.outer(), BgPoint(poly.front().x(), poly.front().y()));
  bg::correct(out);  // orientation as the type says, whichever way the file lists it
  return out;
}

double cross(const Point2& o, const Point2& a, const Point2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}
}  // namespace

double wrapAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

double signedArea(const Polygon2& poly) {
  double a = 0.0;
  for (std::size_t i = 0, n = poly.size(); i < n; ++i) {
    const auto& p = poly[i];
    const auto& q = poly[(i + 1) % n];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

bool contains(const Polygon2& poly, const Point2& p) {
  if (poly.size() < 3) return false;
  return bg::covered_by(BgPoint(p.x(), p.y()), toBoost(poly));
}

double distanceToPolygon(const Polygon2& poly, const Point2& p) {
  if (poly.empty()) return std::numeric_limits<double>::infinity();
  return bg::distance(BgPoint(p.x(), p.y()), toBoost(poly));
}

std::string polygonProblem(const Polygon2& poly) {
  if (poly.size() < 3) return "a polygon needs at least 3 points";
  std::string why;
  if (!bg::is_valid(toBoost(poly), why)) return why;
  return "";
}

std::vector<std::array<int, 3>> triangulate(const Polygon2& poly) {
  std::vector<std::array<int, 3>> tris;
  const int n = static_cast<int>(poly.size());
  if (n < 3) return tris;
  std::vector<int> idx(n);
  for (int i = 0; i < n; ++i) idx[i] = i;
  if (signedArea(poly) < 0.0) std::reverse(idx.begin(), idx.end());  // work counter-clockwise

  auto inside_triangle = [&](const Point2& a, const Point2& b, const Point2& c, const Point2& p) {
    return cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0;
  };
  int guard = 2 * n * n;
  while (idx.size() > 3 && guard-- > 0) {
    bool clipped = false;
    const int m = static_cast<int>(idx.size());
    for (int i = 0; i < m; ++i) {
      const int ia = idx[(i + m - 1) % m], ib = idx[i], ic = idx[(i + 1) % m];
      const Point2 &a = poly[ia], &b = poly[ib], &c = poly[ic];
      if (cross(a, b, c) <= 0.0) continue;  // reflex or degenerate vertex
      bool ear = true;
      for (int j = 0; j < m && ear; ++j) {
        const int ij = idx[j];
        if (ij == ia || ij == ib || ij == ic) continue;
        if (inside_triangle(a, b, c, poly[ij])) ear = false;
      }
      if (!ear) continue;
      tris.push_back({ia, ib, ic});
      idx.erase(idx.begin() + i);
      clipped = true;
      break;
    }
    if (!clipped) break;  // degenerate input: return what we have
  }
  if (idx.size() == 3) tris.push_back({idx[0], idx[1], idx[2]});
  return tris;
}

double distanceToSegment(const Point2& p, const Point2& a, const Point2& b) {
  const Point2 ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0.0) return (p - a).norm();
  const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

void Bounds2::extend(const Point2& p) {
  if (!valid) {
    min = max = p;
    valid = true;
    return;
  }
  min = min.cwiseMin(p);
  max = max.cwiseMax(p);
}

}  // namespace orchard_common
