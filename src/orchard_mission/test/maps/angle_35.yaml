# generated_orchard_seed_701: drawn by scripts/lib/make_orchard.py --seed 701 (rows at 35.0 deg)
# Test map of orchard_mission's gtest ClosedLoopAtAnyRowAngle: scripts/lib/make_orchard.py --seed 701 --angle 35
name: generated_orchard_seed_701
datum: {utm_zone: 32, hemisphere: N, easting: 706795.5983469471, northing: 6172575.909941801}
rows:
- id: a01
  start: [0.0, 0.0]
  end: [60.126, 42.101]
  tree_spacing: 1.56
  trunk_radius: 0.081
  canopy_radius: 1.09
  canopy_height: &id001 [0.61, 3.15]
  missing_trees: [2]
- id: a02
  start: [-2.782, 3.973]
  end: [57.344, 46.073]
  tree_spacing: 1.56
  trunk_radius: 0.081
  canopy_radius: 1.09
  canopy_height: *id001
  missing_trees: [0]
- id: a03
  start: [-5.564, 7.946]
  end: [54.562, 50.046]
  tree_spacing: 1.56
  trunk_radius: 0.081
  canopy_radius: 1.09
  canopy_height: *id001
  missing_trees: [44]
- id: b01
  start: [-8.432, 12.042]
  end: [44.895, 49.381]
  tree_spacing: 1.03
  trunk_radius: 0.086
  canopy_radius: 1.04
  canopy_height: &id002 [0.79, 4.38]
  missing_trees: []
- id: b02
  start: [-10.961, 15.654]
  end: [42.366, 52.994]
  tree_spacing: 1.03
  trunk_radius: 0.086
  canopy_radius: 1.04
  canopy_height: *id002
  missing_trees: []
- id: b03
  start: [-13.491, 19.266]
  end: [39.836, 56.606]
  tree_spacing: 1.03
  trunk_radius: 0.086
  canopy_radius: 1.04
  canopy_height: *id002
  missing_trees: []
- id: c01
  start: [-16.358, 23.362]
  end: [42.293, 64.43]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: &id003 [0.57, 3.45]
  missing_trees: [9, 13]
- id: c02
  start: [-19.226, 27.458]
  end: [39.425, 68.526]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: []
- id: c03
  start: [-22.094, 31.554]
  end: [36.557, 72.622]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: [3, 4, 17, 23]
- id: c04
  start: [-24.962, 35.649]
  end: [33.689, 76.718]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: [0, 9, 11]
- id: c05
  start: [-27.83, 39.745]
  end: [30.821, 80.813]
  tree_spacing: 3.02
  trunk_radius: 0.098
  canopy_radius: 0.77
  canopy_height: *id003
  missing_trees: [16, 17]
zones:
- label: open_field
  polygon:
  - [-14.25, -31.952]
  - [-7.697, -27.363]
  - [-56.176, 41.871]
  - [-62.729, 37.283]
- label: headland
  polygon:
  - [-6.88, -14.583]
  - [4.589, -6.553]
  - [-32.419, 46.298]
  - [-43.887, 38.268]
- label: headland
  polygon:
  - [64.714, 35.547]
  - [76.183, 43.577]
  - [39.175, 96.429]
  - [27.707, 88.399]
- label: headland
  polygon:
  - [61.517, 40.114]
  - [72.985, 48.144]
  - [64.596, 60.124]
  - [53.128, 52.094]
- label: dense_trees
  polygon:
  - [1.391, -1.986]
  - [61.517, 40.114]
  - [53.128, 52.094]
  - [-6.998, 9.994]
- label: end_of_row
  polygon:
  - [-0.247, -3.134]
  - [3.848, -0.266]
  - [-4.54, 11.714]
  - [-8.636, 8.847]
- label: end_of_row
  polygon:
  - [58.994, 38.347]
  - [63.089, 41.215]
  - [54.701, 53.195]
  - [50.605, 50.328]
- label: headland
  polygon:
  - [46.329, 47.333]
  - [64.596, 60.124]
  - [56.669, 71.445]
  - [38.402, 58.654]
- label: dense_trees
  polygon:
  - [-6.998, 9.994]
  - [46.329, 47.333]
  - [38.402, 58.654]
  - [-14.924, 21.314]
- label: end_of_row
  polygon:
  - [-8.636, 8.847]
  - [-4.54, 11.714]
  - [-12.467, 23.035]
  - [-16.563, 20.167]
- label: end_of_row
  polygon:
  - [43.7, 45.492]
  - [47.795, 48.36]
  - [39.869, 59.681]
  - [35.773, 56.813]
- label: headland
  polygon:
  - [43.727, 62.382]
  - [56.669, 71.445]
  - [42.33, 91.924]
  - [29.387, 82.861]
- label: sparse_trees
  polygon:
  - [-14.924, 21.314]
  - [43.727, 62.382]
  - [29.387, 82.861]
  - [-29.264, 41.793]
- label: end_of_row
  polygon:
  - [-16.563, 20.167]
  - [-12.467, 23.035]
  - [-26.806, 43.514]
  - [-30.902, 40.646]
- label: end_of_row
  polygon:
  - [39.516, 59.434]
  - [43.612, 62.302]
  - [29.273, 82.781]
  - [25.177, 79.913]
treatment_areas:
- name: block_c
  polygon:
  - [-16.44, 20.864]
  - [44.669, 63.652]
  - [30.616, 83.722]
  - [-30.493, 40.933]
  tools: [sprayer]
structures:
- type: fence
  points:
  - [-9.009, -18.516]
  - [80.606, 44.233]
  height: 1.2
