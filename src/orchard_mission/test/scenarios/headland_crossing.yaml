# Test scenario (orchard_mission rostests): lane c01|c02 north, then the headland turn into
# c03|c04 southwards. A person walks briskly (1.3 m/s) west across the north headland at
# y = 77.5, timed to pass the lane's exit (x = 65.5) when the tractor leaves it (~57 s), and does
# not give way: the tractor must predict the crossing and yield, never touch them.
map: ../../../../maps/default_orchard.yaml
mission: cherry_turn.yaml
duration: 200
seed: 13
season: summer
start: [65.5, -6.0, 1.5707963]
actors:
  - {type: person, path: [[84.0, 77.5], [56.0, 77.5]], speed: 1.3, start: 44.0, end: 90.0}
faults: []
