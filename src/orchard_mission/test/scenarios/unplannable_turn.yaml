# Test scenario (orchard_mission rostest mission_unplannable_turn): the tractor with a trailer
# (forward only) at the south end of lane a|b of a map whose 6 m north headland is too
# shallow for its turn to lane b|c inside the geofence: it drives the first lane, then halts
# and reports instead of looping out of the orchard.
map: ../maps/shallow_headland.yaml
duration: 90
seed: 19
season: summer
start: [1.75, -6.0, 1.5707963]
actors: []
faults: []
