# generated_orchard_seed_701: drawn by scripts/lib/make_orchard.py --seed 701 (rows at 0.0 deg)
# Test map of orchard_mission's gtest ClosedLoopAtAnyRowAngle: scripts/lib/make_orchard.py --seed 701 --angle 0
name: generated_orchard_seed_701
datum: {utm_zone: 32, hemisphere: N, easting: 706795.5983469471, northing: 6172575.909941801}
rows:
- id: a01
  start: [0.0, 0.0]
  end: [73.4, 0.0]
  tree_spacing: 1.56
  trunk_radius: 0.081
  canopy_radius: 1.09
  canopy_height: &id001 [0.61, 3.15]
  missing_trees: [2]
- id: a02
  start: [0.0, 4.85]
  end: [73.4, 4.85]
  tree_spacing: 1.56
  trunk_radius: 0.081
  canopy_radius: 1.09
  canopy_height: *id001
  missing_trees: [0]
- id: a03
  start: [0.0, 9.7]
  end: [73.4, 9.7]
  tree_spacing: 1.56
  trunk_radius: 0.081
  canopy_radius: 1.09
  canopy_height: *id001
  missing_trees: [44]
- id: b01
  start: [0.0, 14.7]
  end: [65.1, 14.7]
  tree_spacing: 1.03
  trunk_radius: 0.086
  canopy_radius: 1.04
  canopy_height: &id002 [0.79, 4.38]
  missing_trees: []
- id: b02
  start: [0.0, 19.11]
  end: [65.1, 19.11]
  tree_spacing: 1.03
  trunk_radius: 0.086
  canopy_radius: 1.04
  canopy_height: *id002
  missing_trees: []
- id: b03
  start: [0.0, 23.52]
  end: [65.1, 23.52]
  tree_spacing: 1.03
  trunk_radius: 0.086
  canopy_radius: 1.04
  canopy_height: *id002
  missing_trees: []
- id: c01
  start: [0.0, 28.52]
  end: [71.6, 28.52]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: &id003 [0.57, 3.45]
  missing_trees: [9, 13]
- id: c02
  start: [0.0, 33.52]
  end: [71.6, 33.52]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: []
- id: c03
  start: [0.0, 38.52]
  end: [71.6, 38.52]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: [3, 4, 17, 23]
- id: c04
  start: [0.0, 43.52]
  end: [71.6, 43.52]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: [0, 9, 11]
- id: c05
  start: [0.0, 48.52]
  end: [71.6, 48.52]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: [16, 17]
zones:
- label: open_field
  polygon:
  - [-30.0, -18.0]
  - [-22.0, -18.0]
  - [-22.0, 66.52]
  - [-30.0, 66.52]
- label: headland
  polygon:
  - [-14.0, -8.0]
  - [0.0, -8.0]
  - [0.0, 56.52]
  - [-14.0, 56.52]
- label: headland
  polygon:
  - [73.4, -8.0]
  - [87.4, -8.0]
  - [87.4, 56.52]
  - [73.4, 56.52]
- label: headland
  polygon:
  - [73.4, -2.425]
  - [87.4, -2.425]
  - [87.4, 12.2]
  - [73.4, 12.2]
- label: dense_trees
  polygon:
  - [0.0, -2.425]
  - [73.4, -2.425]
  - [73.4, 12.2]
  - [0.0, 12.2]
- label: end_of_row
  polygon:
  - [-2.0, -2.425]
  - [3.0, -2.425]
  - [3.0, 12.2]
  - [-2.0, 12.2]
- label: end_of_row
  polygon:
  - [70.32, -2.425]
  - [75.32, -2.425]
  - [75.32, 12.2]
  - [70.32, 12.2]
- label: headland
  polygon:
  - [65.1, 12.2]
  - [87.4, 12.2]
  - [87.4, 26.02]
  - [65.1, 26.02]
- label: dense_trees
  polygon:
  - [0.0, 12.2]
  - [65.1, 12.2]
  - [65.1, 26.02]
  - [0.0, 26.02]
- label: end_of_row
  polygon:
  - [-2.0, 12.2]
  - [3.0, 12.2]
  - [3.0, 26.02]
  - [-2.0, 26.02]
- label: end_of_row
  polygon:
  - [61.89, 12.2]
  - [66.89, 12.2]
  - [66.89, 26.02]
  - [61.89, 26.02]
- label: headland
  polygon:
  - [71.6, 26.02]
  - [87.4, 26.02]
  - [87.4, 51.02]
  - [71.6, 51.02]
- label: sparse_trees
  polygon:
  - [0.0, 26.02]
  - [71.6, 26.02]
  - [71.6, 51.02]
  - [0.0, 51.02]
- label: end_of_row
  polygon:
  - [-2.0, 26.02]
  - [3.0, 26.02]
  - [3.0, 51.02]
  - [-2.0, 51.02]
- label: end_of_row
  polygon:
  - [66.46, 26.02]
  - [71.46, 26.02]
  - [71.46, 51.02]
  - [66.46, 51.02]
treatment_areas:
- name: block_c
  polygon:
  - [-1.5, 26.52]
  - [73.1, 26.52]
  - [73.1, 51.02]
  - [-1.5, 51.02]
  tools: [sprayer]
structures:
- type: fence
  points:
  - [-18.0, -10.0]
  - [91.4, -10.0]
  height: 1.2
