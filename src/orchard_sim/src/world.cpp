// The simulated orchard and its ray casting (world.hpp).
//
// Geometry, all in the map frame (z up):
// - ground: the plane z = ground_slope_x * x + ground_slope_y * y. Every object stands on it,
//   so vertical extents are expressed as height above the ground, h = z - g(x, y). Along a
//   ray h is linear in the ray parameter, which makes "from the ground to height H" an exact
//   slab test even on the slope.
// - trunks: solid vertical cylinders (trunk_radius) from the ground to canopy_top.
// - canopies: porous vertical cylinders (canopy_radius) between canopy_bottom and canopy_top.
//   A ray crossing a path length L of foliage is stopped with probability 1 - exp(-k L), at
//   an exponentially distributed depth (Beer-Lambert), k = summer or winter extinction.
// - structures: polylines; a fence is a thin vertical strip stopping a ray with
//   fence_hit_probability, a hedge a porous strip kHedgeThickness thick (hedge_extinction),
//   a wall a solid thin strip; all from the ground to `height`.
// - actors: people as vertical cylinders (person_radius, person_height), boxes as
//   axis-aligned boxes standing on the ground.
//
// Independent porous volumes along one ray are combined exactly by drawing one candidate
// stop per volume and keeping the nearest: the minimum of independent exponential stops is
// the stop of the summed extinction, so the order of evaluation does not matter.
//
// Spatial index: a uniform 2D grid (kCellSize) holding the trees (by their canopy footprint)
// and the structure segments, walked with a 2D DDA (Amanatides & Woo) along the ray's
// ground projection; the walk stops at the first cell whose exit lies beyond the nearest hit
// found, so the cost grows with the cells crossed, not with the number of trees. An object
// part registered in several cells is evaluated only in the cell where the ray enters it.
#include "orchard_sim/world.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "orchard_common/geometry.hpp"

namespace orchard_sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kCellSize = 2.0;             ///< m, grid cell edge
constexpr double kHedgeThickness = 0.8;       ///< m, a trimmed orchard hedge
constexpr double kThinHalfThickness = 0.01;   ///< m, registration margin of fences and walls
constexpr double kRegistrationMargin = 0.01;  ///< m, footprints are registered a bit larger
constexpr std::uint32_t kSegmentBit = 0x80000000u;

/// A ray with its height above the ground: h(t) = h0 + hd * t.
struct Ray {
  Eigen::Vector3d o;
  Eigen::Vector3d d;
  double h0 = 0.0;
  double hd = 0.0;
  double a2 = 0.0;  ///< squared length of the ground projection of d
};

/// Intersects [t0, t1] with {t : lo <= p0 + t * pd <= hi}; false when empty.
bool clipSlab(double p0, double pd, double lo, double hi, double& t0, double& t1) {
  if (std::abs(pd) < 1e-15) return p0 >= lo && p0 <= hi && t0 <= t1;
  double a = (lo - p0) / pd;
  double b = (hi - p0) / pd;
  if (a > b) std::swap(a, b);
  t0 = std::max(t0, a);
  t1 = std::min(t1, b);
  return t0 <= t1;
}

/// Interval of the ray inside the vertical cylinder of radius r about a centre at offset
/// (fx, fy) = origin - centre (b = f . d), heights lo..hi above the ground, clipped to
/// [0, tmax].
bool cylinderInterval(const Ray& ray, double fx, double fy, double b, double r, double lo,
                      double hi, double tmax, double& t0, double& t1) {
  const double cc = fx * fx + fy * fy - r * r;
  if (ray.a2 < 1e-18) {  // vertical ray
    if (cc > 0.0) return false;
    t0 = 0.0;
    t1 = tmax;
  } else {
    const double disc = b * b - ray.a2 * cc;
    if (disc < 0.0) return false;
    const double s = std::sqrt(disc);
    t0 = std::max(0.0, (-b - s) / ray.a2);
    t1 = std::min(tmax, (-b + s) / ray.a2);
    if (t0 > t1) return false;
  }
  return clipSlab(ray.h0, ray.hd, lo, hi, t0, t1);
}

bool cylinderInterval(const Ray& ray, const Point2& c, double r, double lo, double hi, double tmax,
                      double& t0, double& t1) {
  const double fx = ray.o.x() - c.x(), fy = ray.o.y() - c.y();
  return cylinderInterval(ray, fx, fy, fx * ray.d.x() + fy * ray.d.y(), r, lo, hi, tmax, t0, t1);
}

/// Uniform in [0, 1) from 53 random bits (portable, unlike std::uniform_real_distribution).
double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// A candidate stop in a porous interval [t0, t1] of extinction k, or +Inf for none.
double porousStop(double t0, double t1, double k, Rng& rng) {
  if (k <= 0.0) return kInf;
  const double t = t0 - std::log1p(-uniform01(rng)) / k;
  return t <= t1 ? t : kInf;
}

std::string paramError(const std::string& field, double value, const std::string& what) {
  std::ostringstream s;
  s << "WorldParams." << field << " = " << value << ": " << what;
  return s.str();
}

}  // namespace

struct World::Impl {
  enum class SegKind { kFence, kHedge, kWall };
  struct Segment {
    Point2 a{0, 0}, u{1, 0}, n{0, 1};
    double length = 0.0;
    double height = 0.0;
    double half = 0.0;  ///< half thickness (hedge), 0 for the thin ones
    SegKind kind = SegKind::kFence;
  };

  orchard_map::OrchardMap map;
  WorldParams params;
  std::vector<ActorSpec> actor_specs;
  double canopy_k = 0.0;
  std::vector<orchard_map::Tree> trees;
  std::vector<Segment> segments;
  double max_top = 0.0;  ///< highest object above the ground, m

  // Grid over the trees and structures.
  Point2 g0{0, 0};
  int nx = 0, ny = 0;
  std::vector<std::uint32_t> cell_start;  ///< CSR offsets, nx * ny + 1
  std::vector<std::uint32_t> items;       ///< tree index, or kSegmentBit | segment index

  std::vector<ActorState> actors;

  Impl(const orchard_map::OrchardMap& m, const Scenario& s, const WorldParams& p)
      : map(m), params(p), actor_specs(s.actors) {
    validate();
    canopy_k =
        s.season == Season::kSummer ? p.canopy_extinction_summer : p.canopy_extinction_winter;
    trees = map.trees();
    for (const auto& st : map.structures()) {
      SegKind kind = SegKind::kFence;
      if (st.type == "hedge") kind = SegKind::kHedge;
      if (st.type == "wall") kind = SegKind::kWall;
      for (std::size_t i = 0; i + 1 < st.points.size(); ++i) {
        Segment seg;
        seg.a = st.points[i];
        const Point2 ab = st.points[i + 1] - st.points[i];
        seg.length = ab.norm();
        if (seg.length < 1e-9) continue;
        seg.u = ab / seg.length;
        seg.n = Point2(-seg.u.y(), seg.u.x());
        seg.height = st.height;
        seg.kind = kind;
        seg.half = kind == SegKind::kHedge ? 0.5 * kHedgeThickness : 0.0;
        segments.push_back(seg);
        max_top = std::max(max_top, st.height);
      }
    }
    for (const auto& t : trees) max_top = std::max(max_top, t.canopy_top);
    buildGrid();
    actors.resize(actor_specs.size());
  }

  void validate() const {
    const WorldParams& p = params;
    auto check = [](bool ok, const std::string& field, double v, const std::string& what) {
      if (!ok) throw std::invalid_argument(paramError(field, v, what));
    };
    check(std::isfinite(p.ground_slope_x) && std::abs(p.ground_slope_x) < 1.0, "ground_slope_x",
          p.ground_slope_x, "must be a gentle slope, |dz/dx| < 1");
    check(std::isfinite(p.ground_slope_y) && std::abs(p.ground_slope_y) < 1.0, "ground_slope_y",
          p.ground_slope_y, "must be a gentle slope, |dz/dy| < 1");
    check(p.canopy_extinction_summer >= 0.0, "canopy_extinction_summer", p.canopy_extinction_summer,
          "must be >= 0");
    check(p.canopy_extinction_winter >= 0.0, "canopy_extinction_winter", p.canopy_extinction_winter,
          "must be >= 0");
    check(p.hedge_extinction >= 0.0, "hedge_extinction", p.hedge_extinction, "must be >= 0");
    check(p.fence_hit_probability >= 0.0 && p.fence_hit_probability <= 1.0, "fence_hit_probability",
          p.fence_hit_probability, "must be in [0, 1]");
    check(p.person_radius > 0.0, "person_radius", p.person_radius, "must be > 0");
    check(p.person_height > 0.0, "person_height", p.person_height, "must be > 0");
    for (std::size_t i = 0; i < actor_specs.size(); ++i) {
      const ActorSpec& a = actor_specs[i];
      if (a.type == ActorSpec::Type::kPerson && a.path.empty()) {
        throw std::invalid_argument("Scenario.actors[" + std::to_string(i) +
                                    "].path: a person needs at least one path point");
      }
      if (a.type == ActorSpec::Type::kBox && (a.size.array() <= 0.0).any()) {
        throw std::invalid_argument("Scenario.actors[" + std::to_string(i) +
                                    "].size: every box size must be > 0");
      }
    }
  }

  double ground(double x, double y) const {
    return params.ground_slope_x * x + params.ground_slope_y * y;
  }

  Ray makeRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    Ray r;
    r.o = o;
    r.d = d;
    r.h0 = o.z() - ground(o.x(), o.y());
    r.hd = d.z() - params.ground_slope_x * d.x() - params.ground_slope_y * d.y();
    r.a2 = d.x() * d.x() + d.y() * d.y();
    return r;
  }

  void buildGrid() {
    orchard_common::Bounds2 b;
    for (const auto& t : trees) {
      const double r = std::max(t.canopy_radius, t.trunk_radius) + kRegistrationMargin;
      b.extend(t.position - Point2(r, r));
      b.extend(t.position + Point2(r, r));
    }
    for (const auto& s : segments) {
      const double r = s.half + kThinHalfThickness + kRegistrationMargin;
      const Point2 e = s.a + s.u * s.length;
      b.extend(s.a.cwiseMin(e) - Point2(r, r));
      b.extend(s.a.cwiseMax(e) + Point2(r, r));
    }
    if (!b.valid) {
      nx = ny = 0;
      cell_start.assign(1, 0);
      return;
    }
    g0 = b.min;
    nx = std::max(1, static_cast<int>(std::ceil((b.max.x() - b.min.x()) / kCellSize)));
    ny = std::max(1, static_cast<int>(std::ceil((b.max.y() - b.min.y()) / kCellSize)));
    std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(nx) * ny);
    auto cellRange = [&](double lo, double hi, int n, double origin, int& i0, int& i1) {
      i0 = std::clamp(static_cast<int>(std::floor((lo - origin) / kCellSize)), 0, n - 1);
      i1 = std::clamp(static_cast<int>(std::floor((hi - origin) / kCellSize)), 0, n - 1);
    };
    for (std::size_t i = 0; i < trees.size(); ++i) {
      const auto& t = trees[i];
      const double r = std::max(t.canopy_radius, t.trunk_radius) + kRegistrationMargin;
      int x0, x1, y0, y1;
      cellRange(t.position.x() - r, t.position.x() + r, nx, g0.x(), x0, x1);
      cellRange(t.position.y() - r, t.position.y() + r, ny, g0.y(), y0, y1);
      for (int iy = y0; iy <= y1; ++iy) {
        for (int ix = x0; ix <= x1; ++ix) {
          cells[static_cast<std::size_t>(iy) * nx + ix].push_back(static_cast<std::uint32_t>(i));
        }
      }
    }
    const double half_diag = 0.5 * std::sqrt(2.0) * kCellSize;
    for (std::size_t i = 0; i < segments.size(); ++i) {
      const auto& s = segments[i];
      const double r = s.half + kThinHalfThickness + kRegistrationMargin;
      const Point2 e = s.a + s.u * s.length;
      int x0, x1, y0, y1;
      cellRange(std::min(s.a.x(), e.x()) - r, std::max(s.a.x(), e.x()) + r, nx, g0.x(), x0, x1);
      cellRange(std::min(s.a.y(), e.y()) - r, std::max(s.a.y(), e.y()) + r, ny, g0.y(), y0, y1);
      for (int iy = y0; iy <= y1; ++iy) {
        for (int ix = x0; ix <= x1; ++ix) {
          const Point2 c = g0 + Point2((ix + 0.5) * kCellSize, (iy + 0.5) * kCellSize);
          if (orchard_common::distanceToSegment(c, s.a, e) <= r + half_diag) {
            cells[static_cast<std::size_t>(iy) * nx + ix].push_back(kSegmentBit |
                                                                    static_cast<std::uint32_t>(i));
          }
        }
      }
    }
    cell_start.assign(cells.size() + 1, 0);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      cell_start[c + 1] = cell_start[c] + static_cast<std::uint32_t>(cells[c].size());
    }
    items.reserve(cell_start.back());
    for (const auto& c : cells) items.insert(items.end(), c.begin(), c.end());
  }

  /// Walks the grid cells crossed by the ray's ground projection over [0, tmax], calling
  /// visit(cell, t_enter, t_exit) in order; the first cell's t_enter is -Inf and the last
  /// one's t_exit +Inf, so the half-open cell intervals cover every t. Stops when visit
  /// returns false.
  template <class Visit>
  void walk(const Ray& ray, double tmax, Visit&& visit) const {
    if (nx == 0 || !(tmax > 0.0)) return;
    const double ox = ray.o.x() - g0.x(), oy = ray.o.y() - g0.y();
    const double dx = ray.d.x(), dy = ray.d.y();
    const double wx = nx * kCellSize, wy = ny * kCellSize;
    double t0 = 0.0, t1 = tmax;
    if (!clipSlab(ox, dx, 0.0, wx, t0, t1) || !clipSlab(oy, dy, 0.0, wy, t0, t1)) return;
    const double tm = 0.5 * (t0 + t1);
    // The cell of the entry point, found just inside the clipped interval.
    const double te = std::min(t0 + 1e-9, tm);
    int ix = std::clamp(static_cast<int>(std::floor((ox + te * dx) / kCellSize)), 0, nx - 1);
    int iy = std::clamp(static_cast<int>(std::floor((oy + te * dy) / kCellSize)), 0, ny - 1);
    const int sx = dx > 0.0 ? 1 : -1, sy = dy > 0.0 ? 1 : -1;
    const bool mx = std::abs(dx) > 1e-15, my = std::abs(dy) > 1e-15;
    double tnx = mx ? ((ix + (sx > 0 ? 1 : 0)) * kCellSize - ox) / dx : kInf;
    double tny = my ? ((iy + (sy > 0 ? 1 : 0)) * kCellSize - oy) / dy : kInf;
    const double dtx = mx ? kCellSize / std::abs(dx) : kInf;
    const double dty = my ? kCellSize / std::abs(dy) : kInf;
    double enter = -kInf;
    for (;;) {
      const double next = std::min(tnx, tny);
      const bool last = next >= t1;
      const double exit = last ? kInf : next;
      if (!visit(static_cast<std::size_t>(iy) * nx + ix, enter, exit) || last) return;
      enter = next;
      if (tnx < tny) {
        ix += sx;
        tnx += dtx;
        if (ix < 0 || ix >= nx) return;
      } else {
        iy += sy;
        tny += dty;
        if (iy < 0 || iy >= ny) return;
      }
    }
  }

  /// Intervals of the ray inside the parts of item `id`, reported as
  /// part(kind, t0, t1, porous_k, fence_probability): solid parts have porous_k = Inf.
  template <class Part>
  void itemParts(std::uint32_t id, const Ray& ray, double tmax, Part&& part) const {
    double t0, t1;
    if ((id & kSegmentBit) == 0) {
      const auto& t = trees[id];
      const double fx = ray.o.x() - t.position.x(), fy = ray.o.y() - t.position.y();
      const double b = fx * ray.d.x() + fy * ray.d.y();
      // Quick reject: the trunk stands inside the canopy's circle (map validation).
      const double rc = std::max(t.canopy_radius, t.trunk_radius);
      if (ray.a2 >= 1e-18 && b * b - ray.a2 * (fx * fx + fy * fy - rc * rc) < 0.0) return;
      if (cylinderInterval(ray, fx, fy, b, t.trunk_radius, 0.0, t.canopy_top, tmax, t0, t1)) {
        part(HitKind::kTrunk, t0, t1, kInf, 1.0);
      }
      if (cylinderInterval(ray, fx, fy, b, t.canopy_radius, t.canopy_bottom, t.canopy_top, tmax, t0,
                           t1)) {
        part(HitKind::kCanopy, t0, t1, canopy_k, 1.0);
      }
      return;
    }
    const Segment& s = segments[id & ~kSegmentBit];
    const Point2 o2(ray.o.x(), ray.o.y());
    const Point2 d2(ray.d.x(), ray.d.y());
    const double u0 = (o2 - s.a).dot(s.u), ud = d2.dot(s.u);
    const double v0 = (o2 - s.a).dot(s.n), vd = d2.dot(s.n);
    if (s.kind == SegKind::kHedge) {
      t0 = 0.0;
      t1 = tmax;
      if (clipSlab(u0, ud, 0.0, s.length, t0, t1) && clipSlab(v0, vd, -s.half, s.half, t0, t1) &&
          clipSlab(ray.h0, ray.hd, 0.0, s.height, t0, t1)) {
        part(HitKind::kStructure, t0, t1, params.hedge_extinction, 1.0);
      }
      return;
    }
    // Thin strip: the crossing of the vertical plane v = 0.
    if (std::abs(vd) < 1e-15) return;
    const double t = -v0 / vd;
    if (t < 0.0 || t > tmax) return;
    const double u = u0 + t * ud, h = ray.h0 + t * ray.hd;
    if (u < 0.0 || u > s.length || h < 0.0 || h > s.height) return;
    const double p = s.kind == SegKind::kWall ? 1.0 : params.fence_hit_probability;
    part(HitKind::kStructure, t, t, kInf, p);
  }

  /// Ray against the actors present; updates best/kind.
  void castActors(const Ray& ray, double tmax, double& best, HitKind& kind) const {
    for (const auto& a : actors) {
      if (!a.present) continue;
      double t0, t1;
      if (a.type == ActorSpec::Type::kPerson) {
        if (!cylinderInterval(ray, a.centre.head<2>(), params.person_radius, 0.0,
                              params.person_height, tmax, t0, t1)) {
          continue;
        }
      } else {
        t0 = 0.0;
        t1 = tmax;
        if (!clipSlab(ray.o.x(), ray.d.x(), a.centre.x() - a.half_size.x(),
                      a.centre.x() + a.half_size.x(), t0, t1) ||
            !clipSlab(ray.o.y(), ray.d.y(), a.centre.y() - a.half_size.y(),
                      a.centre.y() + a.half_size.y(), t0, t1) ||
            !clipSlab(ray.h0, ray.hd, 0.0, 2.0 * a.half_size.z(), t0, t1)) {
          continue;
        }
      }
      if (t0 < best) {
        best = t0;
        kind = a.type == ActorSpec::Type::kPerson ? HitKind::kPerson : HitKind::kBox;
      }
    }
  }
};

World::World(const orchard_map::OrchardMap& map, const Scenario& scenario, WorldParams params)
    : impl_(std::make_unique<Impl>(map, scenario, params)) {
  setTime(0.0);
}

World::~World() = default;
World::World(World&&) noexcept = default;

const orchard_map::OrchardMap& World::map() const { return impl_->map; }
const WorldParams& World::params() const { return impl_->params; }
const std::vector<World::ActorState>& World::actors() const { return impl_->actors; }

double World::groundHeight(const Point2& p) const { return impl_->ground(p.x(), p.y()); }

void World::setTime(double t) {
  Impl& m = *impl_;
  for (std::size_t i = 0; i < m.actor_specs.size(); ++i) {
    const ActorSpec& spec = m.actor_specs[i];
    ActorState& st = m.actors[i];
    st.type = spec.type;
    st.present = t >= spec.start && t < spec.end;
    Point2 p = spec.position;
    if (spec.type == ActorSpec::Type::kPerson) {
      // Walks the polyline from its first point at `speed`, then stays at the last point.
      p = spec.path.front();
      double s = std::max(0.0, t - spec.start) * std::max(0.0, spec.speed);
      for (std::size_t k = 0; k + 1 < spec.path.size(); ++k) {
        const Point2 seg = spec.path[k + 1] - spec.path[k];
        const double len = seg.norm();
        if (s <= len) {
          p = len > 0.0 ? Point2(spec.path[k] + seg * (s / len)) : spec.path[k];
          s = -1.0;
          break;
        }
        s -= len;
        p = spec.path[k + 1];
      }
      st.half_size = Eigen::Vector3d(m.params.person_radius, m.params.person_radius,
                                     0.5 * m.params.person_height);
    } else {
      st.half_size = 0.5 * spec.size;
    }
    st.centre = Eigen::Vector3d(p.x(), p.y(), m.ground(p.x(), p.y()));
  }
}

Hit World::castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double max_range,
                   Rng& rng) const {
  const Impl& m = *impl_;
  const Ray ray = m.makeRay(origin, dir);
  double best = kInf;
  HitKind kind = HitKind::kNone;
  // Ground: h(t) = 0.
  if (ray.h0 <= 0.0) {
    best = 0.0;
    kind = HitKind::kGround;
  } else if (ray.hd < 0.0) {
    const double t = -ray.h0 / ray.hd;
    if (t <= max_range) {
      best = t;
      kind = HitKind::kGround;
    }
  }
  const double tmax = std::min(max_range, best);
  m.castActors(ray, tmax, best, kind);
  // Trees and structures end at max_top above the ground: a rising ray is done there.
  double walk_max = std::min(tmax, best);
  if (ray.hd > 0.0) walk_max = std::min(walk_max, std::max(0.0, (m.max_top - ray.h0) / ray.hd));
  m.walk(ray, walk_max, [&](std::size_t cell, double enter, double exit) {
    for (std::uint32_t k = m.cell_start[cell]; k < m.cell_start[cell + 1]; ++k) {
      m.itemParts(m.items[k], ray, std::min(tmax, best),
                  [&](HitKind pk, double t0, double t1, double porous_k, double p) {
                    // Each part is evaluated once: in the cell where the ray enters it.
                    if (t0 < enter || t0 >= exit || t0 >= best) return;
                    double t = t0;
                    if (std::isfinite(porous_k)) {
                      t = porousStop(t0, t1, porous_k, rng);
                    } else if (p < 1.0 && uniform01(rng) >= p) {
                      t = kInf;
                    }
                    if (t < best) {
                      best = t;
                      kind = pk;
                    }
                  });
    }
    return best > exit;
  });
  if (!(best <= max_range)) return Hit{};
  return Hit{best, kind};
}

double World::skyVisibility(const Point2& p, double antenna_height) const {
  const Impl& m = *impl_;
  // A fixed, deterministic set of sky directions above the 15 deg mask: 8 azimuths on each
  // of 4 elevation rings (20, 30, 45, 65 deg), odd rings turned by half an azimuth step, each
  // direction weighted by cos(elevation) (its share of the sky's solid angle, so the low
  // sky, where most satellites and most foliage shadow are, counts as it should).
  constexpr int kAzimuths = 8;
  constexpr std::array<double, 4> kElevationsDeg{20.0, 30.0, 45.0, 65.0};
  const Eigen::Vector3d o(p.x(), p.y(), m.ground(p.x(), p.y()) + antenna_height);
  double sum = 0.0, weights = 0.0;
  for (std::size_t j = 0; j < kElevationsDeg.size(); ++j) {
    const double el = kElevationsDeg[j] * M_PI / 180.0;
    const double w = std::cos(el);
    for (int i = 0; i < kAzimuths; ++i) {
      const double az = (i + (j % 2 == 1 ? 0.5 : 0.0)) * 2.0 * M_PI / kAzimuths;
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                              std::sin(el));
      const Ray ray = m.makeRay(o, d);
      weights += w;
      if (ray.h0 >= m.max_top || ray.hd <= 0.0) {
        sum += w;
        continue;
      }
      const double tmax = (m.max_top - ray.h0) / ray.hd;
      // Optical depth of canopies and hedges crossed (each part once); walls block.
      double tau = 0.0;
      m.walk(ray, tmax, [&](std::size_t cell, double enter, double exit) {
        for (std::uint32_t k = m.cell_start[cell]; k < m.cell_start[cell + 1]; ++k) {
          m.itemParts(m.items[k], ray, tmax,
                      [&](HitKind pk, double t0, double t1, double porous_k, double prob) {
                        if (t0 < enter || t0 >= exit || pk == HitKind::kTrunk) return;
                        if (std::isfinite(porous_k)) {
                          tau += porous_k * (t1 - t0);
                        } else if (prob >= 1.0) {
                          tau = kInf;  // a wall
                        }
                      });
        }
        return std::isfinite(tau);
      });
      sum += w * std::exp(-tau);
    }
  }
  return sum / weights;
}

}  // namespace orchard_sim
