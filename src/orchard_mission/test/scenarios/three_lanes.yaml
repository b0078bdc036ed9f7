# Three cherry lanes, serpentine, without a trailer (reversing allowed): the next_task rostest.
tractor: {trailer: false}
lead_in: 4.0
tasks:
  - {lane: c01|c02, direction: north, spray: auto}
  - {turn: headland}
  - {lane: c02|c03, direction: south, spray: auto}
  - {turn: headland}
  - {lane: c03|c04, direction: north, spray: auto}
