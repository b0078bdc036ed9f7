# Test map of orchard_mission's rostest mission_unplannable_turn (and the gtest
# Planner.NoTurnLeavesTheGeofence's layout): two lanes 3.5 m apart and a 6 m north headland,
# where a forward-only turn (a trailer) of the tractor's 4.5 m radius cannot fit inside the
# geofence.
name: shallow
datum: {utm_zone: 32, hemisphere: N, easting: 700000.0, northing: 6170000.0}
rows:
  - {id: a, start: [0.0, 0.0], end: [0.0, 40.0], tree_spacing: 2.0, trunk_radius: 0.1,
     canopy_radius: 0.6, canopy_height: [0.5, 2.5]}
  - {id: b, start: [3.5, 0.0], end: [3.5, 40.0], tree_spacing: 2.0, trunk_radius: 0.1,
     canopy_radius: 0.6, canopy_height: [0.5, 2.5]}
  - {id: c, start: [7.0, 0.0], end: [7.0, 40.0], tree_spacing: 2.0, trunk_radius: 0.1,
     canopy_radius: 0.6, canopy_height: [0.5, 2.5]}
zones:
  - {label: headland, polygon: [[-20, -25], [27, -25], [27, 0], [-20, 0]]}
  - {label: dense_trees, polygon: [[-1.75, 0], [8.75, 0], [8.75, 40], [-1.75, 40]]}
  - {label: headland, polygon: [[-1.75, 40], [8.75, 40], [8.75, 46], [-1.75, 46]]}
