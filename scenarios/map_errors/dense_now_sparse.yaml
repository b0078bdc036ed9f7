# Map-error scenario: the WORLD is maps/map_errors/dense_now_sparse.yaml, the default orchard
# with the dense block d01-d06 thinned to a sparse one (a tree every 3 m),
# while the stack is given the a-priori map maps/default_orchard.yaml:
#   scripts/demo --scenario scenarios/map_errors/dense_now_sparse.yaml --map maps/default_orchard.yaml
#   semantic_map_check --scenario scenarios/map_errors/dense_now_sparse.yaml --map maps/default_orchard.yaml
# Open loop the simulator drives the a-priori map's route; 470 s cover every lane of the
# dense block (the default route: d01|d02 .. d06|s01).
map: ../../maps/map_errors/dense_now_sparse.yaml
duration: 470
seed: 31
season: summer
actors:
  # standing beside lane d03|d04, 1.6 m off its centre line: in view (SPEC's validation
  # condition) but outside the tractor's footprint and stop margin (closed loop passes)
  - {type: person, path: [[12.85, 40.0], [12.85, 41.0]], speed: 0.3, start: 0.0}
faults: []
