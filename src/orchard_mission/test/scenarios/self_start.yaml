# Test scenario (orchard_mission rostest mission_self_start): the tractor stands in the south
# headland, 8 m short of lane c01|c02's entry, heading north, and the stack gets no start pose:
# the mission's alignment creep lets the localiser find its heading, then the lane is driven.
map: ../../../../maps/default_orchard.yaml
mission: cherry_lane.yaml
duration: 90
seed: 15
season: summer
start: [65.5, -12.0, 1.5707963]
actors: []
faults: []
