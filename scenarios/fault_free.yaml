# The default scenario without faults and without actors: the reference run (residuals
# should stay below their thresholds all the way).
map: maps/default_orchard.yaml
duration: 600
seed: 1
season: summer
actors: []
faults: []
