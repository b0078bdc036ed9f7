# Training run of the semantic model (scripts/train_semantic): the default orchard and the
# whole default route (every lane: dense, sparse and cherry blocks, headland turns; the run
# ends with the route, about 1090 s), winter (bare trees), people
# walking and standing in the field of view (SPEC.md section 4 "Validation condition"), a crate
# in a headland, and the two sensor faults that change the indicators (a stereo dropout: frames
# without a cloud; a laser blackout). GPS/odometry faults are left out: the samples use the true
# pose. scripts/train_semantic runs it with several seeds; the held-out evaluation
# (scripts/benchmark) uses scenarios/default.yaml and winter.yaml with other seeds and other
# actors.
# Times on the open-loop route (see scenarios/default.yaml): d01|d02 0-67 s (north), d03|d04
# 79-145 (south), d05|d06 157-223, d02|d03 237-303, d04|d05 316-381, d06|s01 399-458,
# s02|s03 472-531, s04|s05 543-602.
map: ../../maps/default_orchard.yaml
duration: 1500  # s; the run ends earlier, when the route does (as scenarios/default.yaml)
seed: 1
season: winter
actors:
  # Walks north beside the lane centre of d01|d02 ahead of the tractor, then stands.
  - {type: person, path: [[3.0, 30.0], [3.0, 70.0]], speed: 0.6, start: 5.0}
  # Comes towards the tractor in lane d03|d04 (driving south), 0.8 m beside its path.
  - {type: person, path: [[12.0, 20.0], [12.0, 60.0]], speed: 0.8, start: 95.0}
  # Stands in the north headland near the end of d05|d06.
  - {type: person, path: [[21.0, 96.0], [21.5, 96.0]], speed: 0.5, start: 150.0}
  # Crosses the south headland east to west while the tractor turns there.
  - {type: person, path: [[40.0, -7.0], [-4.0, -7.0]], speed: 1.0, start: 290.0}
  # Walks in sparse lane s02|s03 beside the tractor's path.
  - {type: person, path: [[38.4, 70.0], [38.4, 15.0]], speed: 0.9, start: 480.0}
  # A crate in the south headland.
  - {type: box, position: [30.0, -9.0], size: [0.6, 0.4, 0.6], start: 0.0}
faults:
  - {sensor: laser, type: blackout, start: 200.0, duration: 3.0}
  - {sensor: stereo, type: dropout, start: 350.0, duration: 8.0}
