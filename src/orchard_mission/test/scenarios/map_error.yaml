# Test scenario (orchard_mission rostests): the stack is given a WRONG map
# (map_error_orchard.yaml: the cherry block's dense-trees zone and its treatment area reach
# 12 m into the north headland) while the simulator uses the true one. Driving lane c01|c02
# north into the headland, the map says dense trees and treatment area where the sensors
# see headland: the sprayer must stay off there (judged by /sim/sprayer on the true map).
# A 2 m GPS step in the lane adds a localisation fault.
map: ../../../../maps/default_orchard.yaml
mission: map_error_lane.yaml
duration: 90
seed: 13
season: summer
start: [65.5, -6.0, 1.5707963]
actors: []
faults:
  - {sensor: gps, type: step, start: 20.0, duration: 8.0, magnitude: [2.0, 0.0]}
