#include "orchard_map/orchard_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "orchard_common/data_file.hpp"

namespace orchard_map {

using orchard_common::DataNode;
using orchard_common::wrapAngle;

namespace {
constexpr const char* kLabelNames[] = {"open_field", "headland", "dense_trees", "sparse_trees",
                                       "end_of_row"};
constexpr double kParallelTolerance = 2.0 * M_PI / 180.0;  // rows closer than 2 deg are parallel
}  // namespace

const char* labelName(Label l) {
  const int i = static_cast<int>(l) - 1;
  return (i >= 0 && i < kNumLabels) ? kLabelNames[i] : "unknown";
}

std::optional<Label> labelFromName(const std::string& name) {
  for (int i = 0; i < kNumLabels; ++i) {
    if (name == kLabelNames[i]) return static_cast<Label>(i + 1);
  }
  return std::nullopt;
}

int labelPriority(Label l) {
  switch (l) {
    case Label::kEndOfRow:
      return 3;
    case Label::kDenseTrees:
    case Label::kSparseTrees:
      return 2;
    case Label::kHeadland:
      return 1;
    case Label::kOpenField:
      return 0;
  }
  return 0;
}

int Row::plantingPositions() const {
  // k = 0 .. floor(length / spacing); the small epsilon keeps an end planted exactly on
  // a multiple of the spacing despite rounding.
  return static_cast<int>(std::floor(length() / tree_spacing + 1e-9)) + 1;
}

LineQuery queryLine(const Point2& start, const Point2& end, const Point2& p, double heading) {
  LineQuery q;
  const Point2 d = end - start;
  const double len = d.norm();
  const Point2 u = len > 0.0 ? Point2(d / len) : Point2(1.0, 0.0);
  const Point2 rel = p - start;
  q.along = rel.dot(u);
  q.lateral_offset = u.x() * rel.y() - u.y() * rel.x();
  const double e = wrapAngle(heading - std::atan2(u.y(), u.x()));
  q.forward = std::abs(e) <= M_PI / 2.0;
  q.heading_error = q.forward ? e : wrapAngle(e + M_PI);
  if (q.heading_error <= -M_PI / 2.0) q.heading_error += M_PI;
  q.within_extent = q.along >= 0.0 && q.along <= len;
  return q;
}

namespace {

Polygon2 readPolygon(const DataNode& n) {
  Polygon2 poly = n.asPoints2(3);
  if (poly.size() > 3 && (poly.front() - poly.back()).norm() < 1e-9) poly.pop_back();  // closed
  const std::string why = orchard_common::polygonProblem(poly);
  if (!why.empty()) n.fail("not a valid simple polygon: " + why);
  if (std::abs(orchard_common::signedArea(poly)) < 1e-6) n.fail("polygon has no area");
  return poly;
}

UtmDatum readDatum(const DataNode& n) {
  n.allowOnly({"utm_zone", "hemisphere", "easting", "northing"});
  const int zone = static_cast<int>(n["utm_zone"].asInt(1, 60));
  const DataNode h = n["hemisphere"];
  const std::string hs = h.asString();
  if (hs != "N" && hs != "S") h.fail("must be N or S");
  // UTM eastings lie within about 160..840 km of a zone; northings 0..10000 km.
  const double e = n["easting"].asDouble(-1.0e6, 2.0e6);
  const double no = n["northing"].asDouble(-1.0e7, 1.0e7);
  return UtmDatum(zone, hs == "N", e, no);
}

Row readRow(const DataNode& n) {
  n.allowOnly({"id", "start", "end", "tree_spacing", "trunk_radius", "canopy_radius",
               "canopy_height", "missing_trees"});
  Row r;
  r.id = n["id"].asString();
  r.start = n["start"].asPoint2();
  r.end = n["end"].asPoint2();
  if ((r.end - r.start).norm() < 0.1)
    n["end"].fail("row end must be at least 0.1 m from its start");
  r.tree_spacing = n["tree_spacing"].asDouble(0.2, 50.0);
  r.trunk_radius = n["trunk_radius"].asDouble(0.005, 2.0);
  r.canopy_radius = n["canopy_radius"].asDouble(0.0, 10.0);
  if (r.canopy_radius < r.trunk_radius) {
    n["canopy_radius"].fail("must be at least the trunk radius (" + std::to_string(r.trunk_radius) +
                            ")");
  }
  const DataNode ch = n["canopy_height"];
  const auto h = ch.asDoubles(2, 2);
  if (h[0] < 0.0 || h[1] <= h[0] || h[1] > 40.0)
    ch.fail("must be [bottom, top], 0 <= bottom < top <= 40 m");
  r.canopy_bottom = h[0];
  r.canopy_top = h[1];
  if (auto m = n.optional("missing_trees")) {
    const int positions = r.plantingPositions();
    std::set<long> seen;
    for (std::size_t i = 0, k = m->size(); i < k; ++i) {
      const DataNode e = m->at(i);
      const long idx = e.asInt(0, positions - 1);
      if (!seen.insert(idx).second) e.fail("tree index listed twice");
      r.missing_trees.push_back(static_cast<int>(idx));
    }
    std::sort(r.missing_trees.begin(), r.missing_trees.end());
  }
  return r;
}

}  // namespace

OrchardMap OrchardMap::loadString(const std::string& text, const std::string& source) {
  return fromNode(DataNode::loadString(text, source));
}

OrchardMap OrchardMap::loadFile(const std::string& path) {
  return fromNode(DataNode::loadFile(path));
}

OrchardMap OrchardMap::fromNode(const DataNode& root) {
  const std::string source = root.file();
  root.allowOnly({"name", "datum", "rows", "zones", "treatment_areas", "structures"});
  OrchardMap m;
  m.source_ = source;
  m.name_ = root["name"].asString();
  m.datum_ = readDatum(root["datum"]);

  const DataNode rows = root["rows"];
  std::map<std::string, std::size_t> ids;
  for (std::size_t i = 0, n = rows.size(1); i < n; ++i) {
    const DataNode rn = rows.at(i);
    Row r = readRow(rn);
    if (!ids.emplace(r.id, i).second) rn["id"].fail("row id is not unique");
    m.rows_.push_back(std::move(r));
  }

  if (auto zones = root.optional("zones")) {
    for (std::size_t i = 0, n = zones->size(); i < n; ++i) {
      const DataNode zn = zones->at(i);
      zn.allowOnly({"label", "polygon"});
      const DataNode ln = zn["label"];
      const auto label = labelFromName(ln.asString());
      if (!label)
        ln.fail("unknown label (open_field, headland, dense_trees, sparse_trees, end_of_row)");
      m.zones_.push_back({*label, readPolygon(zn["polygon"])});
    }
  }

  if (auto areas = root.optional("treatment_areas")) {
    std::set<std::string> names;
    for (std::size_t i = 0, n = areas->size(); i < n; ++i) {
      const DataNode an = areas->at(i);
      an.allowOnly({"name", "polygon", "tools"});
      TreatmentArea a;
      a.name = an["name"].asString();
      if (!names.insert(a.name).second) an["name"].fail("treatment area name is not unique");
      a.polygon = readPolygon(an["polygon"]);
      const DataNode tn = an["tools"];
      a.tools = tn.asStrings();
      if (a.tools.empty()) tn.fail("must list at least one tool");
      m.treatment_areas_.push_back(std::move(a));
    }
  }

  if (auto structures = root.optional("structures")) {
    for (std::size_t i = 0, n = structures->size(); i < n; ++i) {
      const DataNode sn = structures->at(i);
      sn.allowOnly({"type", "points", "height"});
      Structure s;
      const DataNode type = sn["type"];
      s.type = type.asString();
      if (s.type != "fence" && s.type != "hedge" && s.type != "wall") {
        type.fail("unknown structure type (fence, hedge, wall)");
      }
      s.points = sn["points"].asPoints2(2);
      s.height = sn["height"].asDouble(0.05, 20.0);
      m.structures_.push_back(std::move(s));
    }
  }

  m.derive();
  return m;
}

void OrchardMap::derive() {
  // Trees by the stated rule.
  trees_.clear();
  for (std::size_t ri = 0; ri < rows_.size(); ++ri) {
    const Row& r = rows_[ri];
    const Point2 u = r.direction();
    for (int k = 0, n = r.plantingPositions(); k < n; ++k) {
      if (std::binary_search(r.missing_trees.begin(), r.missing_trees.end(), k)) continue;
      Tree t;
      t.row = ri;
      t.index = k;
      t.position = r.start + u * (k * r.tree_spacing);
      t.trunk_radius = r.trunk_radius;
      t.canopy_radius = r.canopy_radius;
      t.canopy_bottom = r.canopy_bottom;
      t.canopy_top = r.canopy_top;
      trees_.push_back(t);
    }
  }

  // Lanes: adjacent parallel rows, sorted across their common direction.
  lanes_.clear();
  std::vector<bool> grouped(rows_.size(), false);
  for (std::size_t seed = 0; seed < rows_.size(); ++seed) {
    if (grouped[seed]) continue;
    const Point2 u = rows_[seed].direction();
    const Point2 normal(-u.y(), u.x());  // left of the seed row's direction
    std::vector<std::size_t> group;
    for (std::size_t j = seed; j < rows_.size(); ++j) {
      if (grouped[j]) continue;
      const double c = std::abs(u.dot(rows_[j].direction()));
      if (std::acos(std::min(1.0, c)) < kParallelTolerance) {
        grouped[j] = true;
        group.push_back(j);
      }
    }
    std::sort(group.begin(), group.end(), [&](std::size_t a, std::size_t b) {
      return normal.dot(rows_[a].start) > normal.dot(rows_[b].start);  // leftmost first
    });
    for (std::size_t g = 0; g + 1 < group.size(); ++g) {
      const Row& left = rows_[group[g]];
      const Row& right = rows_[group[g + 1]];
      const double width = normal.dot(left.start) - normal.dot(right.start);
      if (width <= 0.0 || width > kMaxLaneWidth) continue;
      auto span = [&](const Row& r) {
        const double a = u.dot(r.start), b = u.dot(r.end);
        return std::make_pair(std::min(a, b), std::max(a, b));
      };
      const auto sl = span(left), sr = span(right);
      const double lo = std::max(sl.first, sr.first), hi = std::min(sl.second, sr.second);
      if (hi - lo < 1.0) continue;  // rows do not face each other
      const double c = 0.5 * (normal.dot(left.start) + normal.dot(right.start));
      Lane lane;
      lane.id = left.id + "|" + right.id;
      lane.left_row = group[g];
      lane.right_row = group[g + 1];
      lane.start = u * lo + normal * c;
      lane.end = u * hi + normal * c;
      lane.width = width;
      lanes_.push_back(lane);
    }
  }

  bounds_ = {};
  for (const auto& r : rows_) {
    bounds_.extend(r.start);
    bounds_.extend(r.end);
  }
  for (const auto& z : zones_) {
    for (const auto& p : z.polygon) bounds_.extend(p);
  }
  for (const auto& a : treatment_areas_) {
    for (const auto& p : a.polygon) bounds_.extend(p);
  }
  for (const auto& s : structures_) {
    for (const auto& p : s.points) bounds_.extend(p);
  }
}

std::optional<std::size_t> OrchardMap::rowIndex(const std::string& id) const {
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    if (rows_[i].id == id) return i;
  }
  return std::nullopt;
}

Label OrchardMap::labelAt(const Point2& p) const {
  const Zone* best = nullptr;
  for (const Zone& z : zones_) {
    if (best && labelPriority(z.label) <= labelPriority(best->label)) continue;
    if (orchard_common::contains(z.polygon, p)) best = &z;
  }
  return best ? best->label : Label::kOpenField;
}

std::optional<LineQuery> OrchardMap::nearestRow(const Point2& p, double heading) const {
  std::optional<LineQuery> best;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const double d = orchard_common::distanceToSegment(p, rows_[i].start, rows_[i].end);
    if (d < best_d) {
      best_d = d;
      best = queryLine(rows_[i].start, rows_[i].end, p, heading);
      best->index = i;
    }
  }
  return best;
}

std::optional<LineQuery> OrchardMap::laneAt(const Point2& p, double heading) const {
  for (std::size_t i = 0; i < lanes_.size(); ++i) {
    const Lane& l = lanes_[i];
    LineQuery q = queryLine(l.start, l.end, p, heading);
    if (q.within_extent && std::abs(q.lateral_offset) <= 0.5 * l.width) {
      q.index = i;
      return q;
    }
  }
  return std::nullopt;
}

std::vector<const TreatmentArea*> OrchardMap::treatmentAreasAt(const Point2& p) const {
  std::vector<const TreatmentArea*> out;
  for (const auto& a : treatment_areas_) {
    if (orchard_common::contains(a.polygon, p)) out.push_back(&a);
  }
  return out;
}

bool OrchardMap::toolAllowedAt(const Point2& p, const std::string& tool) const {
  for (const TreatmentArea* a : treatmentAreasAt(p)) {
    if (std::find(a->tools.begin(), a->tools.end(), tool) != a->tools.end()) return true;
  }
  return false;
}

}  // namespace orchard_map
