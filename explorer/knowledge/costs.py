"""The geometric functions the rules need, computed by the mission and handed over as facts.

The rules (rules.lp) own the logic; the numbers come from geometry the reasoner cannot do:

- fSize(x): the entrance width of region x -- a region attribute in the graph (``fsize/2``).
- fDim(rob): the robot diameter -- on the graph's agent node (``fdim/2``).
- fMinDist(x, rob): the path cost from the robot's position to region x through known free space
  (``dist(x, cm)``), from :attr:`RegionCosts.robot_to_region_m`.
- fMinNeigh / fMinCost: costs of moving between two connected regions through known free space
  (``cost(x, y, cm)``, both directions), from :attr:`RegionCosts.edge_cost_m`; the rules pick the
  cheapest chain of regions with them.

Units: metres here, integer centimetres in the facts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from explorer.knowledge.semantic_graph import SemanticGraph


@dataclass
class RegionCosts:
    """Costs for one decision, metres.

    `robot_to_region_m`: fMinDist, path length from the robot's current position to each region it
    can reach through known free space (``math.inf`` = no path: the rules reject the region as
    ``unreachable``). A region left out falls back to the cost of the conn edge from the robot's
    region. `edge_cost_m`: cost of each conn edge (a, b), either order; an edge left out falls back
    to the straight-line distance between the two region centroids (a lower bound).
    `battery_pct`: remaining battery in percent, for operator rules (``battery_pct(N)``).
    `frontier_worth_m`: what each region's open frontier is worth, metres of flight (``worth/2``);
    phi2 ranks the robot's neighbours by fMinDist less it. Empty = the paper's phi2, distance alone.
    `flown_regions`: regions the drone has been inside (``flown/1``); BestRgnHome may route through
    them even when they are not explored.
    `extra_facts`: further facts in clingo syntax for operator rules (e.g. ``"dusty_season."``).
    """

    robot_to_region_m: dict[str, float] = field(default_factory=dict)
    edge_cost_m: dict[tuple[str, str], float] = field(default_factory=dict)
    battery_pct: float | None = None
    frontier_worth_m: dict[str, float] = field(default_factory=dict)
    flown_regions: list[str] = field(default_factory=list)
    extra_facts: list[str] = field(default_factory=list)

    def edge_cost(self, graph: SemanticGraph, a: str, b: str) -> float:
        cost = self.edge_cost_m.get((a, b), self.edge_cost_m.get((b, a)))
        if cost is None:
            ca, cb = graph.regions[a].centroid, graph.regions[b].centroid
            cost = math.dist(ca, cb)
        return float(cost)
