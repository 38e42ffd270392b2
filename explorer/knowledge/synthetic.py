"""Random mine-like semantic graphs, for the reasoner's benchmark, property tests and CLI demos.

A mine's region graph is mostly a tree of tunnels with a few loops. :func:`random_mine_graph`
grows one: region i attaches to an earlier region (so every prefix is connected), `loop_fraction`
of extra edges close loops, and the first `explored_fraction` of the regions are explored (a
connected part around home, as after a real mission). Unexplored regions get random hazards and
entrance widths. Costs are straight-line distances between centroids, as the mission's geodesic
costs would be in open tunnels.
"""

from __future__ import annotations

import math
import random

from explorer.knowledge.costs import RegionCosts
from explorer.knowledge.semantic_graph import Exploration, Gas, RegionNode, SemanticGraph, Vision


def random_mine_graph(n_regions: int, seed: int = 0, explored_fraction: float = 0.6,
                      loop_fraction: float = 0.1, robot_diameter_m: float = 0.6,
                      hazard_fraction: float = 0.25) -> tuple[SemanticGraph, RegionCosts]:
    """A graph of `n_regions` regions (``rgn1`` is home) with the robot in a random explored region,
    and the costs a mission would pass (edge costs and robot-to-region distances, metres)."""
    if n_regions < 1:
        raise ValueError("n_regions must be >= 1")
    rng = random.Random(seed)
    n_explored = max(1, int(round(n_regions * explored_fraction)))
    graph = SemanticGraph(robot_diameter_m=robot_diameter_m)
    centroids: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)]
    for i in range(1, n_regions + 1):
        if i > 1:
            parent = rng.randrange(max(0, i - 6), i - 1) + 1 if rng.random() < 0.8 else rng.randrange(1, i)
            px, py, pz = centroids[parent - 1]
            angle = rng.uniform(0, 2 * math.pi)
            step = rng.uniform(6.0, 15.0)
            centroids.append((px + step * math.cos(angle), py + step * math.sin(angle), pz + rng.uniform(-1, 1)))
        else:
            parent = 0
        explored = i <= n_explored
        vision, gas = Vision.CLEAR, Gas.NOT_FLAMMABLE
        if not explored and rng.random() < hazard_fraction:
            vision = rng.choice([Vision.DUST, Vision.SMOKE, Vision.FOG, Vision.UNKNOWN, Vision.CLEAR])
            gas = rng.choice([Gas.FLAMMABLE, Gas.UNKNOWN, Gas.NOT_FLAMMABLE])
        graph.add_node(RegionNode(
            id=f"rgn{i}", type=rng.choice(["branch", "void"]) if i > 1 else "entry",
            entrance_width_m=rng.uniform(0.4, 3.0), centroid=centroids[i - 1] if i > 1 else centroids[0],
            volume_m3=rng.uniform(20, 400), discovered_time_s=float(i), home=i == 1,
            explored_time_s=float(i) + 1.0 if explored else None,
            exp=Exploration.EXPLORED if explored else Exploration.NOT_EXPLORED, vision=vision, gas=gas))
        if parent:
            graph.add_edge(f"rgn{parent}", f"rgn{i}")
    for _ in range(int(round(loop_fraction * n_regions))):
        a = rng.randrange(1, n_regions + 1)
        b = min(n_regions, a + rng.randrange(2, 8))
        if a != b:
            graph.add_edge(f"rgn{a}", f"rgn{b}")
    robot = f"rgn{rng.randrange(1, n_explored + 1)}"
    graph.set_robot_location(robot)
    return graph, straight_line_costs(graph)


def straight_line_costs(graph: SemanticGraph) -> RegionCosts:
    """Edge costs and robot-to-region costs as straight-line distances between centroids, metres."""
    edge = {(a, b): math.dist(graph.regions[a].centroid, graph.regions[b].centroid) for a, b in graph.edges()}
    here = graph.regions[graph.robot_region].centroid if graph.robot_region else (0.0, 0.0, 0.0)
    to_region = {r: math.dist(here, graph.regions[r].centroid) for r in graph.neighbours(graph.robot_region)} \
        if graph.robot_region else {}
    return RegionCosts(robot_to_region_m=to_region, edge_cost_m=edge)


def move_robot_to_dead_end(graph: SemanticGraph) -> bool:
    """Put the robot in an explored region none of whose neighbours is a candidate-to-be (all
    explored), so that only φ3 can hold. Returns False when there is no such region."""
    for region in graph.regions.values():
        if region.explored and all(graph.regions[n].explored for n in graph.neighbours(region.id)):
            graph.set_robot_location(region.id)
            return True
    return False
