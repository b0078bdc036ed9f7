# Test mission: lane c01|c02 north, spraying, driven 10 m on beyond the rows' north end.
# A sprayer trailer is hitched: forward-only (Dubins) turns.
tractor: {trailer: true}
lead_in: 10.0
tasks:
  - {lane: c01|c02, direction: north, spray: auto}
