# Test scenario (orchard_mission rostest mission_stall): a crate stands in dense-trees lane
# c01|c02 32 m up for the whole run. Dense trees: no avoidance, so the tractor halts before it
# and the mission never progresses: a stall, reported, waited out at idle, then the tractor
# stops and asks the operator; the operator resumes and the count restarts.
map: ../../../../maps/default_orchard.yaml
mission: cherry_lane.yaml
duration: 200
seed: 17
season: summer
start: [65.5, -9.0, 1.5707963]
actors:
  - {type: box, position: [65.5, 32.0], size: [0.6, 0.4, 0.6], start: 0.0}
faults: []
