# Modelled on the paper's Figure 6: tunnels that form two loops, and infeasible regions: a smoke
# branch, a flammable-gas branch and a passage too narrow for the drone with a tunnel beyond it.
name: mine-loops
description: Figure-6 mine with two loops, a smoke branch, a gas branch and a narrow passage
network:
  seed: 11
  nodes:
    west: [0, 0, 1.2]         # portal (on the bounds)
    a:    [8, 0, 1.2]
    b:    [22, 0, 1.2]
    e:    [36, 0, 1.2]
    d:    [8, 12, 1.2]
    c:    [22, 12, 1.2]
    f:    [36, 12, 1.2]
    smoke: [8, 24, 1.2]       # dead end, smoke
    gas:  [22, 24, 1.2]       # dead end, flammable gas
    n0:   [42, 12, 1.2]       # end of the narrow passage
    n1:   [42, 22, 1.2]       # dead end beyond it (infeasible)
  tunnels:
    - {from: west, to: a, width: 2.6, height: 2.4}
    - {from: a, to: b, width: 2.6, height: 2.4}
    - {from: b, to: e, width: 2.6, height: 2.4}
    - {from: d, to: c, width: 2.6, height: 2.4}
    - {from: c, to: f, width: 2.6, height: 2.4}
    - {from: a, to: d, width: 2.6, height: 2.4}
    - {from: b, to: c, width: 2.6, height: 2.4}
    - {from: e, to: f, width: 2.6, height: 2.4}
    - {from: d, to: smoke, width: 2.6, height: 2.4}
    - {from: c, to: gas, width: 2.6, height: 2.4}
    - {from: f, to: n0, width: 0.5, height: 0.6}     # too narrow for the drone
    - {from: n0, to: n1, width: 2.6, height: 2.4}
  roughness: 0.1
start: [2.5, 0, 1.2]
bounds: {min: [0, -4, -0.5], max: [46, 28, 4]}
hazards:
  - {name: smoky, box: {min: [6, 15, -0.5], max: [10, 26, 3.5]}, vision: smoke}
  - {name: gas-pocket, box: {min: [20, 15, -0.5], max: [24, 26, 3.5]}, gas: flammable}
robot: {radius: 0.3, max_speed_mps: 1.0, endurance_s: 900}
missions:
  problem-5: {budget_s: null}
