# Test scenario (orchard_mission rostests): the tractor starts in the south headland below
# lane c01|c02 (cherry block: dense trees, treatment area) and drives it north. A person
# stands in the lane 32 m up from t = 0 and walks away at t = 60 s: the tractor must halt
# before them and wait (dense trees: no avoidance), then carry on and finish the lane.
map: ../../../../maps/default_orchard.yaml
mission: cherry_lane.yaml
duration: 170
seed: 11
season: summer
start: [65.5, -9.0, 1.5707963]
actors:
  - {type: person, path: [[65.5, 32.0], [65.55, 32.0]], speed: 0.01, start: 0.0, end: 60.0}
faults: []
