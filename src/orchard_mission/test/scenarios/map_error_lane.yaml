# Test mission: lane c01|c02 north, spraying, driven 10 m on beyond the rows' north end.
lead_in: 10.0
tasks:
  - {lane: c01|c02, direction: north, spray: auto}
