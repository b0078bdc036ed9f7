# Map-error scenario: the WORLD is maps/map_errors/block_shifted.yaml, the default orchard
# with the dense block d01-d06 planted 4.5 m further west (x -4.5 .. 18),
# while the stack is given the a-priori map maps/default_orchard.yaml:
#   scripts/demo --scenario scenarios/map_errors/block_shifted.yaml --map maps/default_orchard.yaml
#   semantic_map_check --scenario scenarios/map_errors/block_shifted.yaml --map maps/default_orchard.yaml
# Open loop the simulator drives the a-priori map's route; 470 s cover every lane of the
# dense block. Inside the block the shift is invisible (periodic rows); the changed area is
# the block's east edge (lanes d05|d06 and d06|s01 are a 12 m strip with a row on one side).
map: ../../maps/map_errors/block_shifted.yaml
duration: 470
seed: 31
season: summer
actors:
  # standing beside lane d03|d04, 1.6 m off its centre line: in view (SPEC's validation
  # condition) but outside the tractor's footprint and stop margin (closed loop passes)
  - {type: person, path: [[12.85, 40.0], [12.85, 41.0]], speed: 0.3, start: 0.0}
faults: []
