# Modelled on the paper's Figure 1: three entry/exit portals (west, east, north), branching tunnels
# 3.0 m wide and 2.6 m high, one large chamber (a void), dead ends, a flammable-gas branch, a fog
# branch, a dust branch and a passage too narrow for the drone (0.5 m) with a tunnel beyond it.
name: mine
description: Figure-1 mine with three portals, a chamber, gas, fog and dust branches and a narrow passage
network:
  seed: 7
  nodes:
    west:  [0, 0, 1.3]        # portal (on the bounds)
    a:     [12, 0, 1.3]
    b:     [30, 0, 1.3]
    e:     [46, 0, 1.3]
    east:  [60, 0, 1.3]       # portal
    gas:   [12, -14, 1.3]     # dead end, flammable gas
    c:     [30, 16, 1.3]      # the chamber
    north: [30, 30, 1.3]      # portal
    fog:   [16, 19, 1.3]      # dead end, fog
    dust:  [46, -12, 1.3]     # dead end, dust
    d:     [46, 11, 1.3]      # plain dead end
    n0:    [39, 16, 1.3]      # end of the narrow passage
    n1:    [47, 17, 1.3]      # dead end beyond it (infeasible)
  tunnels:
    - {from: west, to: a, width: 3.0, height: 2.6}
    - {from: a, to: b, width: 3.0, height: 2.6}
    - {from: b, to: e, width: 3.0, height: 2.6}
    - {from: e, to: east, width: 3.0, height: 2.6}
    - {from: a, to: gas, width: 3.0, height: 2.6}
    - {from: b, to: c, width: 3.0, height: 2.6}
    - {from: c, to: north, width: 3.0, height: 2.6}
    - {from: c, to: fog, width: 3.0, height: 2.6}
    - {from: e, to: dust, width: 3.0, height: 2.6}
    - {from: e, to: d, width: 3.0, height: 2.6}
    - {from: c, to: n0, width: 0.5, height: 0.6}     # too narrow for the drone (diameter 0.6 m)
    - {from: n0, to: n1, width: 3.0, height: 2.6}
  chambers:
    - {at: c, size: [10, 8, 4]}
  roughness: 0.12
start: [3, 0, 1.3]
bounds: {min: [0, -18, -0.5], max: [60, 30, 5]}
hazards:
  - {name: gas-pocket, box: {min: [10, -16, -0.5], max: [14, -3.5, 3.5]}, gas: flammable}
  - {name: foggy, box: {min: [13.5, 15.5, -0.5], max: [23, 22.5, 3.5]}, vision: fog}
  - {name: dusty, box: {min: [44, -14, -0.5], max: [48, -3.5, 3.5]}, vision: dust}
robot: {radius: 0.3, max_speed_mps: 1.0, endurance_s: 900}
sensor: {range_m: 10.0, h_fov_deg: 360, v_fov_deg: 90, h_res_deg: 1.0, v_res_deg: 1.0, rate_hz: 5, noise_std_m: 0.01}
# The paper's Problems 2-4 gave 470, 340 and 240 s to a drone that needed 571 s for the whole mine
# (Table I, Problem 1): 82, 60 and 42 % of it. Ours explores this mine in about 200 s (README, Table I),
# so the paper's seconds would never bind; the presets keep the paper's fractions of 200 s instead.
missions:
  problem-1: {budget_s: null}
  problem-2: {budget_s: 165}
  problem-3: {budget_s: 120}
  problem-4: {budget_s: 85}
