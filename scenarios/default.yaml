# Default scenario of `scripts/demo` (INTERFACES.md "Scenario file"): the default orchard,
# the full default mission (no `mission:` given: every lane in a serpentine order with
# row-skipping headland turns, sprayer on in the cherry block), summer foliage, a person
# crossing the south headland, a crate left in a dense-trees lane and realistic sensor
# faults spread over the run.
#
# The whole default mission is driven in closed loop by the stack (scripts/demo); the times
# below were chosen on the open-loop default route (RouteFollower, 1.5 m/s in lanes,
# 2 m/s in turns; +-2 s with slip): lane d01|d02 0-67 s, turn 67-79, d03|d04 79-145 (south
# headland 141-158), d05|d06 157-223, d02|d03 237-303, d04|d05 316-381, d06|s01 399-458,
# s02|s03 472-531, s04|s05 543-602.
map: maps/default_orchard.yaml
duration: 1500  # s; the run ends earlier, when the mission does
seed: 1
season: summer
# Where the tractor stands at t = 0 (the default route's start, south end of lane d01|d02,
# facing north); also the operator's initial pose for the localiser (scripts/demo).
start: [2.25, -4.0, 1.5707963]
# A sprayer trailer is hitched: no reversing (the mission plans forward-only Dubins turns).
trailer: true
actors:
  # Walks east across the south headland 12 m in front of the tractor leaving lane d03|d04
  # (t ~ 139 s), then south to the road, where it stays.
  - {type: person, path: [[-6.0, -10.0], [40.0, -10.0], [40.0, -26.0]], speed: 1.2, start: 125.0}
  # A fruit crate left in dense-trees lane d04|d05 near its north end (reached ~ 370 s).
  # Taken away at 420 s: the tractor must wait for it (dense trees: no avoidance).
  - {type: box, position: [15.75, 80.0], size: [0.6, 0.4, 0.6], start: 0.0, end: 420.0}
faults:
  # RTK position jump of 2 m across the rows while under the canopy of lane d03|d04.
  - {sensor: gps, type: step, start: 100.0, duration: 8.0, magnitude: [2.0, 0.0]}
  # Gyro bias of 0.015 rad/s (0.86 deg/s) in lane d05|d06.
  - {sensor: gyro, type: bias, start: 165.0, duration: 30.0, magnitude: 0.015}
  # Frozen position output when leaving the foliage of d05|d06 into the north headland.
  - {sensor: gps, type: freeze, start: 220.0, duration: 6.0}
  # No fixes at all for 15 s in the middle of lane d02|d03.
  - {sensor: gps, type: dropout, start: 260.0, duration: 15.0}
  # Steering transducer offset of 0.04 rad (2.3 deg) in lane d04|d05.
  - {sensor: steering, type: offset, start: 330.0, duration: 20.0, magnitude: 0.04}
  # Laser blackout (no returns) for 3 s in lane d06|s01.
  - {sensor: laser, type: blackout, start: 420.0, duration: 3.0}
  # Stereo camera stops publishing for 8 s in sparse lane s02|s03.
  - {sensor: stereo, type: dropout, start: 480.0, duration: 8.0}
  # A second, smaller jump along the rows (hard for the row localiser) in lane s04|s05.
  - {sensor: gps, type: step, start: 560.0, duration: 6.0, magnitude: [0.0, -1.5]}
