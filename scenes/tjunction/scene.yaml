# Tiny: three closed 8 m arms, 2.5 m wide and high, meeting at a junction. For tests and demos.
name: tjunction
description: Three short closed tunnels meeting at a T junction
network:
  seed: 1
  nodes:
    j: [0, 0, 1.25]
    east: [8, 0, 1.25]
    west: [-8, 0, 1.25]
    south: [0, -8, 1.25]
  tunnels:
    - {from: j, to: east, width: 2.5, height: 2.5}
    - {from: j, to: west, width: 2.5, height: 2.5}
    - {from: j, to: south, width: 2.5, height: 2.5}
start: [0, 0, 1.25]
missions:
  unlimited: {budget_s: null}
