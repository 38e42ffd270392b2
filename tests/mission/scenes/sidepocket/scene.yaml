# A test scene: a tunnel from the start with a side tunnel 5 m in, whose flammable pocket begins 2 m
# inside it; the main tunnel goes on 25 m and turns north into a 12 m branch. The pocket must close
# the side tunnel and nothing else: the main tunnel and the branch beyond are explored.
name: sidepocket
description: A flammable pocket in a side tunnel next to the start
network:
  seed: 5
  nodes:
    s: [0, 0, 1.25]
    j: [5, 0, 1.25]
    side: [5, 10, 1.25]
    e: [30, 0, 1.25]
    f: [30, 12, 1.25]
  tunnels:
    - {from: s, to: j, width: 2.5, height: 2.5}
    - {from: j, to: side, width: 2.5, height: 2.5}
    - {from: j, to: e, width: 2.5, height: 2.5}
    - {from: e, to: f, width: 2.5, height: 2.5}
start: [0, 0, 1.25]
hazards:
  - {name: gas-side, box: {min: [3.5, 3.25, -0.5], max: [6.5, 11.5, 3.5]}, gas: flammable}
missions:
  unlimited: {budget_s: null}
