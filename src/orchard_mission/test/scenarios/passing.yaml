# Test scenario (orchard_mission rostests): the tractor drives dense-trees lane c01|c02 north
# (x = 65.5, footprint edge at x = 66.4). A picker stands at the tree line of row c02 between two
# trunks (x = 67.45, y = 31.25; radius 0.25 m: 0.8 m beside the footprint) for good: the tractor
# must pass them slowly (rules `passing:`), not halt for them and not brush them.
map: ../../../../maps/default_orchard.yaml
mission: cherry_lane.yaml
duration: 120
seed: 23
season: summer
start: [65.5, -9.0, 1.5707963]
actors:
  - {type: person, path: [[67.45, 31.25], [67.45, 31.3]], speed: 0.01, start: 0.0}
faults: []
