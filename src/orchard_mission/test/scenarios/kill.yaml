# Test scenario (orchard_mission rostest mission_kill): lane c01|c02 north, spraying; the
# checker kills the mission supervisor at t = 25 s.
map: ../../../../maps/default_orchard.yaml
mission: cherry_lane.yaml
duration: 60
seed: 14
season: summer
start: [65.5, -6.0, 1.5707963]
actors: []
faults: []
