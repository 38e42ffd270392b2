# Tiny: one straight 15 m tunnel, open to the outside at x = 0 (a portal), a dead end at x = 16.25.
name: corridor
description: One straight 15 m tunnel with a portal and a dead end
network:
  seed: 1
  nodes:
    portal: [0, 0, 1.25]
    end: [15, 0, 1.25]
  tunnels:
    - {from: portal, to: end, width: 2.5, height: 2.5}
start: [2, 0, 1.25]
bounds: {min: [0, -3, -0.5], max: [18, 3, 3.5]}
missions:
  unlimited: {budget_s: null}
