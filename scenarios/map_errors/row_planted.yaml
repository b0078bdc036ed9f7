# Map-error scenario: the WORLD is maps/default_orchard.yaml, whose rows d03 and d04 stand
# where the a-priori map maps/map_errors/grubbed_rows.yaml (the grubbed_rows world read as the
# map) has open ground: rows planted that the map lacks.
#   semantic_map_check --scenario scenarios/map_errors/row_planted.yaml \
#     --map maps/map_errors/grubbed_rows.yaml --route world
# The map's own route has no lane there, so the simulator drives the WORLD's route (--route
# world): lanes d02|d03, d03|d04, d04|d05 run over what the map calls open ground. 470 s cover
# every lane of the dense block. Winter, another seed than the other map-error scenarios.
map: ../../maps/default_orchard.yaml
duration: 470
seed: 37
season: winter
actors:
  # standing beside lane d03|d04, 1.6 m off its centre line: in view (SPEC's validation
  # condition) but outside the tractor's footprint and stop margin (closed loop passes)
  - {type: person, path: [[12.85, 40.0], [12.85, 41.0]], speed: 0.3, start: 0.0}
faults: []
