#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "orchard_common/data_file.hpp"
#include "orchard_map/orchard_map.hpp"

using orchard_common::DataFileError;
using orchard_map::Label;
using orchard_map::OrchardMap;

namespace {

const std::string kDefaultMap = std::string(ORCHARD_MAPS_DIR) + "/default_orchard.yaml";

const char* kSmallMap = R"(name: small
datum: {utm_zone: 32, hemisphere: N, easting: 700000.0, northing: 6170000.0}
rows:
  - {id: a, start: [0.0, 0.0], end: [0.0, 10.0], tree_spacing: 3.0, trunk_radius: 0.1,
     canopy_radius: 0.5, canopy_height: [0.5, 2.0], missing_trees: [1]}
  - {id: b, start: [4.0, 0.0], end: [4.0, 9.0], tree_spacing: 3.0, trunk_radius: 0.1,
     canopy_radius: 0.5, canopy_height: [0.5, 2.0]}
)";

std::string withZones(const std::string& zones) { return std::string(kSmallMap) + zones; }

// Replaces the first occurrence of `from` in text by `to`.
std::string edit(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

DataFileError loadError(const std::string& text) {
  try {
    OrchardMap::loadString(text, "maps/test.yaml");
  } catch (const DataFileError& e) {
    return e;
  }
  ADD_FAILURE() << "map loaded although invalid";
  return DataFileError("", 0, "", "", "");
}

}  // namespace

TEST(OrchardMap, TreesFollowTheRowRule) {
  const auto m = OrchardMap::loadString(kSmallMap, "small.yaml");
  // Row a: 10 m / 3 m -> k = 0..3 (at 0, 3, 6, 9), k = 1 missing. Row b ends exactly on k = 3.
  std::vector<double> ya, yb;
  for (const auto& t : m.trees()) (t.row == 0 ? ya : yb).push_back(t.position.y());
  EXPECT_EQ(ya, (std::vector<double>{0.0, 6.0, 9.0}));
  EXPECT_EQ(yb, (std::vector<double>{0.0, 3.0, 6.0, 9.0}));
}

TEST(OrchardMap, LabelPriorityOnOverlappingPolygons) {
  // end_of_row and dense overlap at (1, 1); headland and dense at (1, 5); sparse and dense
  // (equal priority) at (3, 5): the zone listed first wins. Order in the file is reversed
  // from the priority on purpose.
  const auto m = OrchardMap::loadString(withZones(R"(zones:
  - {label: open_field, polygon: [[-10, -10], [10, -10], [10, 10], [-10, 10]]}
  - {label: headland, polygon: [[0, 4], [2, 4], [2, 6], [0, 6]]}
  - {label: sparse_trees, polygon: [[2.5, 4], [4, 4], [4, 6], [2.5, 6]]}
  - {label: dense_trees, polygon: [[0, 0], [4, 0], [4, 9], [0, 9]]}
  - {label: end_of_row, polygon: [[0, 0], [2, 0], [2, 2], [0, 2]]}
)"),
                                        "zones.yaml");
  EXPECT_EQ(m.labelAt({1, 1}), Label::kEndOfRow);
  EXPECT_EQ(m.labelAt({1, 5}), Label::kDenseTrees);
  EXPECT_EQ(m.labelAt({3, 5}), Label::kSparseTrees);  // listed before dense_trees
  EXPECT_EQ(m.labelAt({3, 8}), Label::kDenseTrees);
  EXPECT_EQ(m.labelAt({-5, -5}), Label::kOpenField);
  EXPECT_EQ(m.labelAt({50, 50}), Label::kOpenField);  // outside every polygon
}

TEST(OrchardMap, NearestRowOffsetAndHeadingError) {
  const auto m = OrchardMap::loadString(kSmallMap, "small.yaml");
  // Row a runs north along x = 0; a point at x = 1 is 1 m to its right.
  auto q = m.nearestRow({1.0, 5.0}, M_PI / 2.0);
  ASSERT_TRUE(q);
  EXPECT_EQ(q->index, 0u);
  EXPECT_NEAR(q->lateral_offset, -1.0, 1e-12);
  EXPECT_NEAR(q->along, 5.0, 1e-12);
  EXPECT_NEAR(q->heading_error, 0.0, 1e-12);
  EXPECT_TRUE(q->forward);
  // Driving south, 0.1 rad to the left of the row line.
  q = m.nearestRow({3.5, 2.0}, -M_PI / 2.0 + 0.1);
  ASSERT_TRUE(q);
  EXPECT_EQ(q->index, 1u);
  EXPECT_NEAR(q->lateral_offset, 0.5, 1e-12);
  EXPECT_FALSE(q->forward);
  EXPECT_NEAR(q->heading_error, 0.1, 1e-12);
  // Beyond the row end the nearest segment still decides; extent is flagged.
  q = m.nearestRow({0.2, 12.0}, 0.0);
  ASSERT_TRUE(q);
  EXPECT_EQ(q->index, 0u);
  EXPECT_FALSE(q->within_extent);
}

TEST(OrchardMap, LaneBetweenAdjacentRows) {
  const auto m = OrchardMap::loadString(kSmallMap, "small.yaml");
  ASSERT_EQ(m.lanes().size(), 1u);
  const auto& lane = m.lanes()[0];
  EXPECT_EQ(lane.id, "a|b");  // a is on the left driving north
  EXPECT_NEAR(lane.width, 4.0, 1e-12);
  EXPECT_NEAR(lane.length(), 9.0, 1e-12);  // common extent of both rows
  auto q = m.laneAt({1.5, 4.0}, M_PI / 2.0 + 0.05);
  ASSERT_TRUE(q);
  EXPECT_NEAR(q->lateral_offset, 0.5, 1e-12);  // 0.5 m left of the centre line x = 2
  EXPECT_NEAR(q->heading_error, 0.05, 1e-12);
  EXPECT_FALSE(m.laneAt({1.5, -1.0}, 0.0));  // before the rows
  EXPECT_FALSE(m.laneAt({-1.0, 4.0}, 0.0));  // outside the rows
}

TEST(OrchardMap, DefaultMapIsTheChaptersSite) {
  const auto m = OrchardMap::loadFile(kDefaultMap);
  ASSERT_GE(m.rows().size(), 10u);
  int with_missing = 0;
  for (const auto& r : m.rows()) {
    EXPECT_GE(r.length(), 60.0) << r.id;
    EXPECT_LE(r.length(), 100.0) << r.id;
    with_missing += r.missing_trees.empty() ? 0 : 1;
  }
  EXPECT_GT(with_missing, 3);
  // Lanes inside a block are 4-5 m wide.
  int block_lanes = 0;
  for (const auto& l : m.lanes()) {
    if (l.width >= 4.0 && l.width <= 5.0) ++block_lanes;
  }
  EXPECT_GE(block_lanes, 9);
  bool fence = false;
  for (const auto& s : m.structures()) fence = fence || s.type == "fence";
  EXPECT_TRUE(fence);
  // The five semantic states are all present.
  EXPECT_EQ(m.labelAt({11.25, 45.0}), Label::kDenseTrees);
  EXPECT_EQ(m.labelAt({42.5, 40.0}), Label::kSparseTrees);
  EXPECT_EQ(m.labelAt({40.0, -8.0}), Label::kHeadland);
  EXPECT_EQ(m.labelAt({40.0, 85.0}), Label::kHeadland);    // staggered north headland
  EXPECT_EQ(m.labelAt({40.0, -26.0}), Label::kOpenField);  // the road
  EXPECT_EQ(m.labelAt({11.25, 1.0}), Label::kEndOfRow);
  // Spraying only in the cherry block, not in the headland or other blocks.
  EXPECT_TRUE(m.toolAllowedAt({70.5, 30.0}, "sprayer"));
  EXPECT_FALSE(m.toolAllowedAt({70.5, 30.0}, "mower"));
  EXPECT_FALSE(m.toolAllowedAt({42.5, 30.0}, "sprayer"));
  EXPECT_FALSE(m.toolAllowedAt({70.5, -8.0}, "sprayer"));
  // The datum puts the site at Taastrup, Denmark (55.67 N, 12.30 E).
  const auto g = m.datum().mapToWgs84({0.0, 0.0});
  EXPECT_NEAR(g.latitude, 55.67, 0.05);
  EXPECT_NEAR(g.longitude, 12.30, 0.05);
}

TEST(OrchardMap, ValidationNamesFileFieldAndValue) {
  struct Case {
    std::string text;
    std::string field;
    std::string value;
  };
  const std::string base = kSmallMap;
  const std::vector<Case> cases = {
      {edit(base, "tree_spacing: 3.0", "tree_spacing: -1.5"), "rows[0].tree_spacing", "'-1.5'"},
      {edit(base, "tree_spacing: 3.0", "tree_spacing: fast"), "rows[0].tree_spacing", "'fast'"},
      {edit(base, "hemisphere: N", "hemisphere: X"), "datum.hemisphere", "'X'"},
      {edit(base, "utm_zone: 32", "utm_zone: 61"), "datum.utm_zone", "'61'"},
      {edit(base, "id: b", "id: a"), "rows[1].id", "'a'"},
      {edit(base, "missing_trees: [1]", "missing_trees: [4]"), "rows[0].missing_trees[0]", "'4'"},
      {edit(base, "canopy_height: [0.5, 2.0]", "canopy_height: [2.0, 0.5]"),
       "rows[0].canopy_height", "[2.0, 0.5]"},
      {edit(base, "end: [0.0, 10.0]", "end: [0.0, 10.0, 3.0]"), "rows[0].end", "[0.0, 10.0, 3.0]"},
      {edit(base, "name: small", "nmae: small"), "nmae", ""},
      {edit(base, "name: small\n", ""), "name", ""},
      {base + "zones:\n  - {label: orchard, polygon: [[0, 0], [1, 0], [1, 1]]}\n", "zones[0].label",
       "'orchard'"},
      {base + "zones:\n  - {label: headland, polygon: [[0, 0], [2, 2], [2, 0], [0, 2]]}\n",
       "zones[0].polygon", ""},
      {base + "structures:\n  - {type: moat, points: [[0, 0], [1, 0]], height: 1}\n",
       "structures[0].type", "'moat'"},
      {base + "treatment_areas:\n  - {name: t, polygon: [[0, 0], [1, 0], [1, 1]], tools: []}\n",
       "treatment_areas[0].tools", ""},
  };
  for (const auto& c : cases) {
    const auto e = loadError(c.text);
    EXPECT_EQ(e.file(), "maps/test.yaml");
    EXPECT_EQ(e.field(), c.field) << e.what();
    if (!c.value.empty()) {
      EXPECT_EQ(e.value(), c.value) << e.what();
    }
    EXPECT_GT(e.line(), 0) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
  }
}

TEST(OrchardMap, MissingFileIsAnErrorNotACrash) {
  try {
    OrchardMap::loadFile("/nonexistent/orchard.yaml");
    FAIL() << "loaded a missing file";
  } catch (const DataFileError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/orchard.yaml");
  }
}

TEST(OrchardMap, GarbageNeverCrashes) {
  // Truncations of a valid map at every byte either load or throw DataFileError.
  std::ifstream in(kDefaultMap);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  ASSERT_GT(text.size(), 1000u);
  int loaded = 0;
  for (std::size_t n = 0; n < text.size(); n += 37) {
    try {
      OrchardMap::loadString(text.substr(0, n), "cut.yaml");
      ++loaded;
    } catch (const DataFileError&) {
    }
  }
  SUCCEED() << loaded << " truncations still valid";
}
