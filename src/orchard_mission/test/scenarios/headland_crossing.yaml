# Test scenario (orchard_mission rostests): lane c01|c02 north, then the headland turn into
# c03|c04 southwards. A person walks briskly (1.3 m/s) west across the north headland at
# y = 77.5, timed to meet the tractor in its headland turn (~65 s), and does
# not give way: the tractor must predict the crossing and yield, never touch them.
map: ../../../../maps/default_orchard.yaml
mission: cherry_turn.yaml
duration: 200
seed: 13
season: summer
start: [65.5, -6.0, 1.5707963]
actors:
  - {type: person, path: [[84.0, 77.5], [56.0, 77.5]], speed: 1.3, start: 60.0, end: 106.0}
faults: []
