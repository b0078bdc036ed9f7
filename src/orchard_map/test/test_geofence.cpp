#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "orchard_map/geofence.hpp"
#include "orchard_map/orchard_map.hpp"

using orchard_map::Geofence;
using orchard_map::OrchardMap;

namespace {

// Two zones with a 6 m gap between them (x 10..16): a block and a headland beside it.
const char* kMap = R"(name: fenced
datum: {utm_zone: 32, hemisphere: N, easting: 700000.0, northing: 6170000.0}
rows:
  - {id: a, start: [2.0, 2.0], end: [2.0, 18.0], tree_spacing: 2.0, trunk_radius: 0.1,
     canopy_radius: 0.5, canopy_height: [0.5, 2.0]}
zones:
  - {label: dense_trees, polygon: [[0, 0], [10, 0], [10, 20], [0, 20]]}
  - {label: headland, polygon: [[16, 0], [30, 0], [30, 20], [16, 20]]}
)";

}  // namespace

TEST(Geofence, InsideZonesAndWithinTheMarginIsInside) {
  const auto map = OrchardMap::loadString(kMap, "fenced.yaml");
  const Geofence fence(map, 2.0);
  EXPECT_TRUE(fence.contains({5, 10}));
  EXPECT_TRUE(fence.contains({11.5, 10}));          // 1.5 m beyond the block
  EXPECT_NEAR(fence.outside({13, 10}), 1.0, 1e-9);  // 3 m from both zones, margin 2 m
  EXPECT_NEAR(fence.outside({5, 25}), 3.0, 1e-9);   // 5 m north of the block
  // Beyond a corner the distance is Euclidean: (35, 26) is (5, 6) from (30, 20).
  EXPECT_NEAR(fence.outside({35, 26}), std::hypot(5.0, 6.0) - 2.0, 1e-9);
  EXPECT_EQ(Geofence(map, 0.0).outside({30, 20}), 0.0);  // the boundary belongs to the area
}

TEST(Geofence, BadMarginOrNoZonesIsAnError) {
  const auto map = OrchardMap::loadString(kMap, "fenced.yaml");
  EXPECT_THROW(Geofence(map, -1.0), std::invalid_argument);
  EXPECT_THROW(Geofence(map, std::nan("")), std::invalid_argument);
  std::string no_zones(kMap);
  no_zones = no_zones.substr(0, no_zones.find("zones:"));
  const auto bare = OrchardMap::loadString(no_zones, "bare.yaml");
  try {
    Geofence f(bare, 1.0);
    FAIL() << "a map without zones gave a geofence";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bare.yaml"), std::string::npos) << e.what();
  }
}
