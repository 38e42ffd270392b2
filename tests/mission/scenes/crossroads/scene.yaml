# A test scene: a junction with four arms. East is a normal dead-end tunnel; north holds flammable
# gas beyond its entrance; west is foggy beyond its entrance; south is a 0.5 m passage (too narrow
# for a 0.6 m drone) leading to a small room.
name: crossroads
description: Four arms - open, gas, fog, too narrow - for the mission safety tests
network:
  seed: 3
  nodes:
    j: [0, 0, 1.25]
    east: [9, 0, 1.25]
    north: [0, 10, 1.25]
    west: [-10, 0, 1.25]
    room: [0, -9, 1.25]
  tunnels:
    - {from: j, to: east, width: 2.5, height: 2.5}
    - {from: j, to: north, width: 2.5, height: 2.5}
    - {from: j, to: west, width: 2.5, height: 2.5}
    - {from: j, to: room, width: 0.5, height: 0.5}
  chambers:
    - {at: room, size: [3, 3, 2.5]}
start: [0, 0, 1.25]
hazards:
  - {name: gas-north, box: {min: [-2, 4, -0.5], max: [2, 12, 3.5]}, gas: flammable}
  - {name: fog-west, box: {min: [-12, -2, -0.5], max: [-4, 2, 3.5]}, vision: fog}
missions:
  unlimited: {budget_s: null}
  short: {budget_s: 40}
