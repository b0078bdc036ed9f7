// Coverage order of the lanes of a map: the serpentine lane order with row skipping that the
// mission's default mission (orchard_mission) and the simulator's open-loop route (orchard_sim)
// both use; one implementation here, where both already depend. ROS-free.
//  1. Lanes are grouped into blocks: consecutive lanes of OrchardMap::lanes() (left to right
//     across parallel rows) that are parallel, share a row and span the same extent along the
//     rows (row ends within 1 m). Blocks of more than 12 lanes are split into chunks so the
//     exact ordering search stays small (2^12 * 12^2 steps).
//  2. Within a block the order is the Hamiltonian path (Held-Karp) minimising the lateral
//     headland distance, with a large penalty for consecutive lanes closer than 2R (a plain
//     U-turn then fits): the skip-one pattern 0, 2, 4, 1, 3 for five lanes at half the turn
//     diameter; only when no such order exists two closer lanes are joined (an omega turn).
//  3. Blocks west to east; the first lane is the westernmost, driven from its south end; each
//     next lane is entered from the headland the previous one left into.
#pragma once

#include <cstddef>
#include <vector>

#include "orchard_map/orchard_map.hpp"

namespace orchard_map {

struct LaneDrive {
  std::size_t lane = 0;  ///< index into OrchardMap::lanes()
  bool forward = true;   ///< Lane::start -> Lane::end
};

/// std::invalid_argument unless turning_radius > 0.
std::vector<LaneDrive> coverageOrder(const OrchardMap& map, double turning_radius);

}  // namespace orchard_map
