# generated_orchard_seed_701: drawn by scripts/lib/make_orchard.py --seed 701 (rows at 60.0 deg)
# Test map of orchard_mission's gtest ClosedLoopAtAnyRowAngle: scripts/lib/make_orchard.py --seed 701 --angle 60
name: generated_orchard_seed_701
datum: {utm_zone: 32, hemisphere: N, easting: 706795.5983469471, northing: 6172575.909941801}
rows:
- id: a01
  start: [0.0, 0.0]
  end: [36.7, 63.566]
  tree_spacing: 1.56
  trunk_radius: 0.081
  canopy_radius: 1.09
  canopy_height: &id001 [0.61, 3.15]
  missing_trees: [2]
- id: a02
  start: [-4.2, 2.425]
  end: [32.5, 65.991]
  tree_spacing: 1.56
  trunk_radius: 0.081
  canopy_radius: 1.09
  canopy_height: *id001
  missing_trees: [0]
- id: a03
  start: [-8.4, 4.85]
  end: [28.3, 68.416]
  tree_spacing: 1.56
  trunk_radius: 0.081
  canopy_radius: 1.09
  canopy_height: *id001
  missing_trees: [44]
- id: b01
  start: [-12.731, 7.35]
  end: [19.819, 63.728]
  tree_spacing: 1.03
  trunk_radius: 0.086
  canopy_radius: 1.04
  canopy_height: &id002 [0.79, 4.38]
  missing_trees: []
- id: b02
  start: [-16.55, 9.555]
  end: [16.0, 65.933]
  tree_spacing: 1.03
  trunk_radius: 0.086
  canopy_radius: 1.04
  canopy_height: *id002
  missing_trees: []
- id: b03
  start: [-20.369, 11.76]
  end: [12.181, 68.138]
  tree_spacing: 1.03
  trunk_radius: 0.086
  canopy_radius: 1.04
  canopy_height: *id002
  missing_trees: []
- id: c01
  start: [-24.699, 14.26]
  end: [11.101, 76.267]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: &id003 [0.57, 3.45]
  missing_trees: [9, 13]
- id: c02
  start: [-29.029, 16.76]
  end: [6.771, 78.767]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: []
- id: c03
  start: [-33.359, 19.26]
  end: [2.441, 81.267]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: [3, 4, 17, 23]
- id: c04
  start: [-37.689, 21.76]
  end: [-1.889, 83.767]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: [0, 9, 11]
- id: c05
  start: [-42.02, 24.26]
  end: [-6.22, 86.267]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: [16, 17]
zones:
- label: open_field
  polygon:
  - [0.588, -34.981]
  - [4.588, -28.053]
  - [-68.608, 14.207]
  - [-72.608, 7.279]
- label: headland
  polygon:
  - [-0.072, -16.124]
  - [6.928, -4.0]
  - [-48.948, 28.26]
  - [-55.948, 16.136]
- label: headland
  polygon:
  - [43.628, 59.566]
  - [50.628, 71.691]
  - [-5.248, 103.951]
  - [-12.248, 91.826]
- label: headland
  polygon:
  - [38.8, 62.354]
  - [45.8, 74.478]
  - [33.134, 81.791]
  - [26.134, 69.666]
- label: dense_trees
  polygon:
  - [2.1, -1.213]
  - [38.8, 62.354]
  - [26.134, 69.666]
  - [-10.566, 6.1]
- label: end_of_row
  polygon:
  - [1.1, -2.945]
  - [3.6, 1.386]
  - [-9.066, 8.698]
  - [-11.566, 4.368]
- label: end_of_row
  polygon:
  - [37.26, 59.686]
  - [39.76, 64.017]
  - [27.094, 71.329]
  - [24.594, 66.999]
- label: headland
  polygon:
  - [21.984, 62.478]
  - [33.134, 81.791]
  - [21.166, 88.701]
  - [10.016, 69.388]
- label: dense_trees
  polygon:
  - [-10.566, 6.1]
  - [21.984, 62.478]
  - [10.016, 69.388]
  - [-22.534, 13.01]
- label: end_of_row
  polygon:
  - [-11.566, 4.368]
  - [-9.066, 8.698]
  - [-21.034, 15.608]
  - [-23.534, 11.278]
- label: end_of_row
  polygon:
  - [20.379, 59.698]
  - [22.879, 64.028]
  - [10.911, 70.938]
  - [8.411, 66.608]
- label: headland
  polygon:
  - [13.266, 75.017]
  - [21.166, 88.701]
  - [-0.485, 101.201]
  - [-8.385, 87.517]
- label: sparse_trees
  polygon:
  - [-22.534, 13.01]
  - [13.266, 75.017]
  - [-8.385, 87.517]
  - [-44.185, 25.51]
- label: end_of_row
  polygon:
  - [-23.534, 11.278]
  - [-21.034, 15.608]
  - [-42.685, 28.108]
  - [-45.185, 23.778]
- label: end_of_row
  polygon:
  - [10.696, 70.566]
  - [13.196, 74.896]
  - [-8.455, 87.396]
  - [-10.955, 83.066]
treatment_areas:
- name: block_c
  polygon:
  - [-23.717, 11.961]
  - [13.583, 76.566]
  - [-7.635, 88.816]
  - [-44.935, 24.211]
  tools: [sprayer]
structures:
- type: fence
  points:
  - [-0.34, -20.588]
  - [54.36, 74.155]
  height: 1.2
