# Test scenario (orchard_mission rostests): lane c01|c02 north, then the headland turn into
# c03|c04 southwards. A person walks across the north headland at the turn (y = 78) and
# stops there for 20 s: in the headland the tractor may avoid or wait, never touch them.
map: ../../../../maps/default_orchard.yaml
mission: cherry_turn.yaml
duration: 200
seed: 12
season: summer
start: [65.5, -6.0, 1.5707963]
actors:
  - {type: person, path: [[82.0, 79.0], [72.0, 79.0]], speed: 0.8, start: 40.0, end: 80.0}
faults: []
