# Test mission: one lane of the cherry block (the treatment area, dense trees), spraying.
# A sprayer trailer is hitched: forward-only (Dubins) turns.
tractor: {trailer: true}
lead_in: 4.0
tasks:
  - {lane: c01|c02, direction: north, spray: auto}
