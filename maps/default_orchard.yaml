# Default orchard of Orchard Supervisor, modelled on the test site of Blanke et al. (2012),
# Fig. 2 (University of Copenhagen's experimental orchard at Hoejbakkegaard, Taastrup, DK):
# a road in open field to the south, a headland at both row ends, a dense-trees block,
# a sparse-trees block and a cherry block framed as the only area where spraying is allowed.
#
# Frame: `map` = UTM zone 32N grid shifted to the datum (x east, y north, metres).
# Rows run grid north; trunks stand at start + k * tree_spacing. A tractor with a 4.5 m
# minimum turning radius cannot turn into the next 4.5-5 m lane and must skip a row.
#
#   y=104 +----------------------- north headland ------------------------+
#   y= 90 | d01 .. d06 (dense)  |                                          |
#   y= 80 |                     | s01 .. s06 (sparse)|                     |
#   y= 70 |                     |                    | c01..c04 (cherry,   | hedge
#         |                     |                    |  treatment area)    | x=90
#  fence  |                     |                    |                     |
#  x=-10  y=  0 +--------------- south headland (-14 .. 0) -----------------+
#   y=-22 .. -30: road (open field)
name: hoejbakkegaard_like_orchard
datum: {utm_zone: 32, hemisphere: N, easting: 706300.0, northing: 6172500.0}
rows:
  # dense apple block: 6 rows x 90 m, 4.5 m row spacing, a tree every 1.25 m
  - {id: d01, start: [0.0, 0.0], end: [0.0, 90.0], tree_spacing: 1.25, trunk_radius: 0.09, canopy_radius: 1.1, canopy_height: [0.5, 4.0], missing_trees: []}
  - {id: d02, start: [4.5, 0.0], end: [4.5, 90.0], tree_spacing: 1.25, trunk_radius: 0.09, canopy_radius: 1.1, canopy_height: [0.5, 4.0], missing_trees: [12, 13, 40]}
  - {id: d03, start: [9.0, 0.0], end: [9.0, 90.0], tree_spacing: 1.25, trunk_radius: 0.09, canopy_radius: 1.1, canopy_height: [0.5, 4.0], missing_trees: []}
  - {id: d04, start: [13.5, 0.0], end: [13.5, 90.0], tree_spacing: 1.25, trunk_radius: 0.09, canopy_radius: 1.1, canopy_height: [0.5, 4.0], missing_trees: [25]}
  - {id: d05, start: [18.0, 0.0], end: [18.0, 90.0], tree_spacing: 1.25, trunk_radius: 0.09, canopy_radius: 1.1, canopy_height: [0.5, 4.0], missing_trees: [60, 61]}
  - {id: d06, start: [22.5, 0.0], end: [22.5, 90.0], tree_spacing: 1.25, trunk_radius: 0.09, canopy_radius: 1.1, canopy_height: [0.5, 4.0], missing_trees: []}
  # sparse pear block: 6 rows x 80 m, 5 m row spacing, a tree every 3 m, many gaps
  - {id: s01, start: [30.0, 0.0], end: [30.0, 80.0], tree_spacing: 3.0, trunk_radius: 0.08, canopy_radius: 0.8, canopy_height: [0.7, 2.8], missing_trees: [5, 14]}
  - {id: s02, start: [35.0, 0.0], end: [35.0, 80.0], tree_spacing: 3.0, trunk_radius: 0.08, canopy_radius: 0.8, canopy_height: [0.7, 2.8], missing_trees: [3, 9, 20]}
  - {id: s03, start: [40.0, 0.0], end: [40.0, 80.0], tree_spacing: 3.0, trunk_radius: 0.08, canopy_radius: 0.8, canopy_height: [0.7, 2.8], missing_trees: [11]}
  - {id: s04, start: [45.0, 0.0], end: [45.0, 80.0], tree_spacing: 3.0, trunk_radius: 0.08, canopy_radius: 0.8, canopy_height: [0.7, 2.8], missing_trees: [2, 17, 18]}
  - {id: s05, start: [50.0, 0.0], end: [50.0, 80.0], tree_spacing: 3.0, trunk_radius: 0.08, canopy_radius: 0.8, canopy_height: [0.7, 2.8], missing_trees: [7]}
  - {id: s06, start: [55.0, 0.0], end: [55.0, 80.0], tree_spacing: 3.0, trunk_radius: 0.08, canopy_radius: 0.8, canopy_height: [0.7, 2.8], missing_trees: [15, 22]}
  # cherry block (treatment area): 4 rows x 70 m, 5 m row spacing, big canopies
  - {id: c01, start: [63.0, 0.0], end: [63.0, 70.0], tree_spacing: 2.5, trunk_radius: 0.12, canopy_radius: 1.4, canopy_height: [0.8, 5.0], missing_trees: []}
  - {id: c02, start: [68.0, 0.0], end: [68.0, 70.0], tree_spacing: 2.5, trunk_radius: 0.12, canopy_radius: 1.4, canopy_height: [0.8, 5.0], missing_trees: [10]}
  - {id: c03, start: [73.0, 0.0], end: [73.0, 70.0], tree_spacing: 2.5, trunk_radius: 0.12, canopy_radius: 1.4, canopy_height: [0.8, 5.0], missing_trees: [19, 20]}
  - {id: c04, start: [78.0, 0.0], end: [78.0, 70.0], tree_spacing: 2.5, trunk_radius: 0.12, canopy_radius: 1.4, canopy_height: [0.8, 5.0], missing_trees: []}
zones:
  # the road south of the orchard
  - {label: open_field, polygon: [[-20.0, -30.0], [100.0, -30.0], [100.0, -22.0], [-20.0, -22.0]]}
  # headlands; the north one follows the staggered row ends of the three blocks
  - {label: headland, polygon: [[-8.0, -14.0], [88.0, -14.0], [88.0, 0.0], [-8.0, 0.0]]}
  - {label: headland, polygon: [[-8.0, 90.0], [27.5, 90.0], [27.5, 80.0], [57.5, 80.0], [57.5, 70.0], [88.0, 70.0], [88.0, 104.0], [-8.0, 104.0]]}
  # tree blocks; the lanes between blocks take the stricter label (dense): d06|s01 (x = 26.25)
  # belongs to the dense block, s06|c01 (x = 59) to the cherry block
  - {label: dense_trees, polygon: [[-2.25, 0.0], [27.5, 0.0], [27.5, 90.0], [-2.25, 90.0]]}
  - {label: sparse_trees, polygon: [[27.5, 0.0], [57.5, 0.0], [57.5, 80.0], [27.5, 80.0]]}
  - {label: dense_trees, polygon: [[57.5, 0.0], [80.5, 0.0], [80.5, 70.0], [57.5, 70.0]]}
  # row ends: the last 3 m of the planted rows and the first 2 m of the headland beyond their
  # last trees. The sparse rows' 3 m spacing stops at y = 78 (26 x 3 m), short of their nominal
  # end at 80: their band is 75..80 (it was 77..82, 2 m off the trees, until the semantic
  # evaluation showed the sensors could not agree with it).
  - {label: end_of_row, polygon: [[-2.25, -2.0], [80.5, -2.0], [80.5, 3.0], [-2.25, 3.0]]}
  - {label: end_of_row, polygon: [[-2.25, 87.0], [27.5, 87.0], [27.5, 92.0], [-2.25, 92.0]]}
  - {label: end_of_row, polygon: [[27.5, 75.0], [57.5, 75.0], [57.5, 80.0], [27.5, 80.0]]}
  - {label: end_of_row, polygon: [[57.5, 67.0], [80.5, 67.0], [80.5, 72.0], [57.5, 72.0]]}
treatment_areas:
  # spraying from the lane s06|c01 (x = 59) would drift onto the pears: not in the area
  - {name: cherry_block, polygon: [[60.0, -1.5], [80.5, -1.5], [80.5, 71.5], [60.0, 71.5]], tools: [sprayer]}
structures:
  - {type: fence, points: [[-10.0, -18.0], [-10.0, 100.0]], height: 1.2}
  - {type: hedge, points: [[90.0, -18.0], [90.0, 100.0]], height: 2.5}
