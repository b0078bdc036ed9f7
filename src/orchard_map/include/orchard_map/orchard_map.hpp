// The a-priori semantic-annotated metric map of the orchard (INTERFACES.md "Map file").
// ROS-free: loads and validates the YAML map, derives trees and lanes, answers the
// queries the localiser, the semantic supervisor and the mission planner ask.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "orchard_common/geometry.hpp"
#include "orchard_map/geodesy.hpp"

namespace orchard_common {
class DataNode;
}

namespace orchard_map {

using orchard_common::Point2;
using orchard_common::Polygon2;

/// Semantic states; values equal orchard_msgs/SemanticState constants.
enum class Label : std::uint8_t {
  kOpenField = 1,
  kHeadland = 2,
  kDenseTrees = 3,
  kSparseTrees = 4,
  kEndOfRow = 5,
};
constexpr int kNumLabels = 5;

/// "open_field", "headland", "dense_trees", "sparse_trees", "end_of_row".
const char* labelName(Label l);
/// Inverse of labelName; nullopt for an unknown name.
std::optional<Label> labelFromName(const std::string& name);
/// Priority of overlapping zone polygons: end_of_row > dense = sparse > headland > open_field.
int labelPriority(Label l);

struct Row {
  std::string id;
  Point2 start{0, 0};
  Point2 end{0, 0};
  double tree_spacing = 1.5;
  double trunk_radius = 0.08;
  double canopy_radius = 0.9;
  double canopy_bottom = 0.6;  ///< canopy_height[0], m above ground
  double canopy_top = 3.2;     ///< canopy_height[1]
  std::vector<int> missing_trees;

  double length() const { return (end - start).norm(); }
  Point2 direction() const { return (end - start).normalized(); }
  /// Planting positions k = 0, 1, ... with start + k * spacing not past end.
  int plantingPositions() const;
};

struct Tree {
  std::size_t row = 0;  ///< index into OrchardMap::rows()
  int index = 0;        ///< k along the row
  Point2 position{0, 0};
  double trunk_radius = 0.0;
  double canopy_radius = 0.0;
  double canopy_bottom = 0.0;
  double canopy_top = 0.0;
};

struct Zone {
  Label label = Label::kOpenField;
  Polygon2 polygon;
};

struct TreatmentArea {
  std::string name;
  Polygon2 polygon;
  std::vector<std::string> tools;
};

struct Structure {
  std::string type;  ///< fence | hedge | wall
  std::vector<Point2> points;
  double height = 1.0;
};

/// A drivable lane between two adjacent parallel rows (derived, not in the file).
struct Lane {
  std::string id;            ///< "<left row id>|<right row id>"
  std::size_t left_row = 0;  ///< row on the left when driving start -> end
  std::size_t right_row = 0;
  Point2 start{0, 0};  ///< centre line over the rows' common extent
  Point2 end{0, 0};
  double width = 0.0;  ///< row-to-row distance
  Point2 direction() const { return (end - start).normalized(); }
  double length() const { return (end - start).norm(); }
};

/// Where a pose is relative to a row or lane line.
struct LineQuery {
  std::size_t index = 0;        ///< row or lane index
  double lateral_offset = 0.0;  ///< signed distance to the line, + = left of start->end
  double along = 0.0;           ///< distance from `start` along the line
  double heading_error = 0.0;   ///< heading minus line direction, folded to (-pi/2, pi/2]
  bool forward = true;          ///< heading within +-90 deg of start->end
  bool within_extent = true;    ///< 0 <= along <= length
};

class OrchardMap {
 public:
  /// Loads and validates a map file; throws orchard_common::DataFileError naming file,
  /// field and value for anything invalid.
  static OrchardMap loadFile(const std::string& path);
  /// Same, from text; `source` names it in errors.
  static OrchardMap loadString(const std::string& text, const std::string& source);

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }
  const UtmDatum& datum() const { return datum_; }
  const std::vector<Row>& rows() const { return rows_; }
  const std::vector<Tree>& trees() const { return trees_; }
  const std::vector<Zone>& zones() const { return zones_; }
  const std::vector<TreatmentArea>& treatmentAreas() const { return treatment_areas_; }
  const std::vector<Structure>& structures() const { return structures_; }
  const std::vector<Lane>& lanes() const { return lanes_; }
  /// Bounds of everything in the map.
  const orchard_common::Bounds2& bounds() const { return bounds_; }

  /// Index of the row with this id, or nullopt.
  std::optional<std::size_t> rowIndex(const std::string& id) const;

  /// Semantic label at p by the zone priority rule; open field outside every polygon.
  /// Among equal priorities the zone listed first in the file wins.
  Label labelAt(const Point2& p) const;

  /// Row whose segment is nearest to p (nullopt only for a map without rows).
  std::optional<LineQuery> nearestRow(const Point2& p, double heading) const;
  /// Lane containing p between its two rows and within its extent, else nullopt.
  std::optional<LineQuery> laneAt(const Point2& p, double heading) const;

  /// Treatment areas containing p.
  std::vector<const TreatmentArea*> treatmentAreasAt(const Point2& p) const;
  /// True when p lies in a treatment area that lists `tool`.
  bool toolAllowedAt(const Point2& p, const std::string& tool) const;

  /// Lanes are pairs of adjacent parallel rows at most this far apart (m).
  static constexpr double kMaxLaneWidth = 8.0;

 private:
  static OrchardMap fromNode(const orchard_common::DataNode& root);
  void derive();

  std::string name_;
  std::string source_;
  UtmDatum datum_;
  std::vector<Row> rows_;
  std::vector<Tree> trees_;
  std::vector<Zone> zones_;
  std::vector<TreatmentArea> treatment_areas_;
  std::vector<Structure> structures_;
  std::vector<Lane> lanes_;
  orchard_common::Bounds2 bounds_;
};

/// Line query of p against the line start->end (used for rows and lanes).
LineQuery queryLine(const Point2& start, const Point2& end, const Point2& p, double heading);

}  // namespace orchard_map
