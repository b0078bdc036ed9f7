# The default scenario without faults and without actors: the reference run (residuals
# should stay below their thresholds all the way).
map: maps/default_orchard.yaml
duration: 600
seed: 1
season: summer
# Where the tractor stands at t = 0 (the default route's start, south end of lane d01|d02,
# facing north); also the operator's initial pose for the localiser (scripts/demo).
start: [2.25, -4.0, 1.5707963]
actors: []
faults: []
