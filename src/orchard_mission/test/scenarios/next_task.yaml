# Test scenario (orchard_mission rostests): three cherry lanes (three_lanes.yaml). A person
# stands in lane c02|c03 (x = 70.5) 2.5 m inside its north row ends until t = 230 s, blocking
# the entrance the turn from c01|c02 leads to. The tractor halts before entering, the stall
# is reported, waited out, then the lane is left for later (stall `next_task`): it drives
# c03|c04 first (entered from the north, where it stands), turns in the south headland and
# comes back to c02|c03 from the south, when the person has gone, and finishes.
map: ../../../../maps/default_orchard.yaml
mission: three_lanes.yaml
duration: 420
seed: 29
season: summer
start: [65.5, -9.0, 1.5707963]
actors:
  - {type: person, path: [[70.5, 67.5], [70.5, 67.55]], speed: 0.01, start: 0.0, end: 230.0}
faults: []
