// Coverage order on the default orchard: every lane once, consecutive lanes of a block at least
// 2R apart (skip-one in the dense block), entered from the headland the previous one left into.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "orchard_map/coverage.hpp"

using orchard_map::OrchardMap;

namespace {
OrchardMap defaultMap() {
  return OrchardMap::loadFile(std::string(ORCHARD_MAPS_DIR) + "/default_orchard.yaml");
}
}  // namespace

TEST(CoverageOrder, EveryLaneOnceSkippingRowsForTheTurningRadius) {
  const OrchardMap map = defaultMap();
  const auto order = orchard_map::coverageOrder(map, 4.5);
  ASSERT_EQ(order.size(), map.lanes().size());
  std::set<std::size_t> seen;
  for (const auto& d : order) seen.insert(d.lane);
  EXPECT_EQ(seen.size(), map.lanes().size());
  // Dense block (lanes 4.5 m apart < 2R = 9 m): skip-one, 0, 2, 4, 1, 3.
  std::vector<std::string> ids;
  for (std::size_t k = 0; k < 5; ++k) ids.push_back(map.lanes()[order[k].lane].id);
  EXPECT_EQ(ids, (std::vector<std::string>{"d01|d02", "d03|d04", "d05|d06", "d02|d03", "d04|d05"}));
  // Starts at the south end of the westernmost lane; directions alternate within a block (each
  // lane is entered where the previous one left).
  EXPECT_TRUE(order[0].forward);
  for (std::size_t k = 1; k < 5; ++k) EXPECT_NE(order[k].forward, order[k - 1].forward) << k;
}

TEST(CoverageOrder, SmallRadiusIsPlainSerpentineAndBadRadiusIsAnError) {
  const OrchardMap map = defaultMap();
  const auto order = orchard_map::coverageOrder(map, 2.0);  // 2R = 4 m < 4.5 m lanes
  ASSERT_GE(order.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(order[k].lane, k);
  EXPECT_THROW(orchard_map::coverageOrder(map, 0.0), std::invalid_argument);
}
