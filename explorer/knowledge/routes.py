"""fMinNeigh and fMinCost: the cheapest chain of regions from the robot's region to each goal.

The rules decide which regions a route may pass through (``trav/1``) and which regions are goals
(``target/1`` for φ3, ``home/1`` for φ4); this function only does the arithmetic, a Dijkstra over the
conn edges between allowed regions with the edge costs in integer centimetres (the same numbers the
rules see as ``cost/3``). A goal that is not itself allowed is entered by a last step only.
Measured against a clingo #minimize route choice in benchmarks/bench_reasoner.py's history: the
#minimize version took 0.15-0.4 s on 500 regions; this one well under a millisecond. The reasoner
passes the routes as one shortest-path tree (:func:`route_tree`: one route_parent/2 fact per region
on a route, not one fact per step of every route) and the rules walk it back from the goal they
choose.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Iterable


def route_tree(start: str, allowed: set[str], goals: Iterable[str],
               neighbours: Callable[[str], list[str]], edge_cost_cm: Callable[[str, str], int],
               ) -> tuple[dict[str, int], dict[str, str]]:
    """The cheapest routes from `start` through `allowed` regions (`start` counts as allowed) to
    every reachable goal, as (goal -> cost cm, region -> the region before it on its route). The
    second map is one shortest-path tree rooted at `start`, cut down to the regions on some goal's
    route; following it back from a goal gives that goal's route. Ties are broken by region id, so
    the answer is stable."""
    dist: dict[str, int] = {start: 0}
    parent: dict[str, str] = {}
    queue: list[tuple[int, str]] = [(0, start)]
    done: set[str] = set()
    while queue:
        d, node = heapq.heappop(queue)
        if node in done:
            continue
        done.add(node)
        for nb in neighbours(node):
            if nb not in allowed or nb in done:
                continue
            nd = d + edge_cost_cm(node, nb)
            if nd < dist.get(nb, nd + 1) or (nd == dist.get(nb) and node < parent.get(nb, node)):
                dist[nb], parent[nb] = nd, node
                heapq.heappush(queue, (nd, nb))
    costs: dict[str, int] = {}
    tree: dict[str, str] = {}
    for goal in goals:
        if goal in done:
            costs[goal], node = dist[goal], goal
        else:  # entered by a last step from the cheapest reached neighbour
            entries = [(dist[nb] + edge_cost_cm(nb, goal), nb) for nb in neighbours(goal) if nb in done]
            if not entries:
                continue
            costs[goal], tree[goal] = min(entries)
            node = tree[goal]
        while node != start and node not in tree:
            tree[node] = parent[node]
            node = tree[node]
    return costs, tree


def cheapest_routes(start: str, allowed: set[str], goals: Iterable[str],
                    neighbours: Callable[[str], list[str]], edge_cost_cm: Callable[[str, str], int],
                    ) -> dict[str, tuple[int, list[str]]]:
    """Goal -> (cost cm, [start, ..., goal]) for every goal reachable from `start` through `allowed`
    regions: :func:`route_tree` with each goal's route spelled out."""
    costs, tree = route_tree(start, allowed, goals, neighbours, edge_cost_cm)
    out: dict[str, tuple[int, list[str]]] = {}
    for goal, cost in costs.items():
        path = [goal]
        while path[-1] != start:
            path.append(tree[path[-1]])
        out[goal] = (cost, path[::-1])
    return out
