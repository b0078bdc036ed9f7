# Map-error scenario: the WORLD is maps/map_errors/cherry_cleared.yaml, the default orchard
# with the north half of cherry rows c01 and c02 cleared (last trees at y = 35), inside the
# treatment area (the world's treatment area ends with the trees),
# while the stack is given the a-priori map maps/default_orchard.yaml:
#   scripts/demo --scenario scenarios/map_errors/cherry_cleared.yaml --map maps/default_orchard.yaml
#   semantic_map_check --scenario scenarios/map_errors/cherry_cleared.yaml --map maps/default_orchard.yaml
# Open loop the simulator drives the a-priori map's whole route; the cherry lanes come last
# (from ~1000 s). The mission's map-error rostest drives lane c01|c02 through it closed loop.
map: ../../maps/map_errors/cherry_cleared.yaml
duration: 1250
seed: 31
season: summer
actors:
  # standing beside lane d03|d04, 1.6 m off its centre line: in view (SPEC's validation
  # condition) but outside the tractor's footprint and stop margin (closed loop passes)
  - {type: person, path: [[12.85, 40.0], [12.85, 41.0]], speed: 0.3, start: 0.0}
faults: []
