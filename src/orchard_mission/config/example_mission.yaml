# Example mission for maps/default_orchard.yaml (orchard_mission::loadMissionFile; the
# format is documented in the README). A scenario refers to it with `mission: <path>` or
# inlines the same map under `mission:`.
#
# tractor: (all optional; defaults = orchard_sim's tractor)
#   wheelbase: m, rear to front axle          min_turning_radius: m at the rear axle centre
#   length, width: m of the footprint (tractor + implement), rear_overhang: m behind the axle
#   trailer: true = trailer hitched, never reverse (Dubins curves instead of Reeds-Shepp)
#   treatment_speed: m/s while treating in rows   max_speed: m/s, never exceeded
# lead_in: m driven straight beyond the row ends before and after a lane (default 4)
# tasks: in order; each one of
#   {lane: X|Y, direction: north|south|east|west, spray: auto|none|[[from, to], ...], tool: sprayer}
#       drive the lane between adjacent rows X and Y (either order) in `direction` (default:
#       northwards, or from the lane's start for an east-west lane). spray: auto = the whole rows' extent; segments are
#       m from the entry end of the rows. The tool gate still allows the tool only inside a
#       treatment area listing it.
#   {turn: headland}   headland turn between the lane before and the lane after; inserted
#       automatically between two consecutive lane tasks when not written
#   {goto: [x, y], heading: deg}   transit to a map point (heading optional, CCW from east)
tractor:
  wheelbase: 1.9
  min_turning_radius: 4.5
  length: 3.6
  width: 1.8
  rear_overhang: 0.8
  trailer: true
  treatment_speed: 1.5
  max_speed: 3.0
lead_in: 4.0
tasks:
  # cherry block (the treatment area): spray the lanes between c01..c04
  - {lane: c01|c02, direction: north, spray: auto}
  - {turn: headland}
  - {lane: c03|c04, direction: south, spray: auto}
  # back north through the middle lane (an omega turn: only 5 m over), spraying only its
  # southern half (segments are m from the entry end of the rows, here the south end)
  - {lane: c02|c03, direction: north, spray: [[0.0, 35.0]]}
  # park in the north-east corner of the headland, facing south
  - {goto: [84.0, 88.0], heading: -90}
