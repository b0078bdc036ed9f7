# Test mission: lane c01|c02 north, a headland turn, lane c03|c04 south (cherry block).
# A sprayer trailer is hitched: forward-only (Dubins) turns.
tractor: {trailer: true}
lead_in: 4.0
tasks:
  - {lane: c01|c02, direction: north, spray: auto}
  - {turn: headland}
  - {lane: c03|c04, direction: south, spray: auto}
