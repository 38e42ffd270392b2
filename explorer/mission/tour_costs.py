"""The geometry a tour is planned on (`TourCosts`): the costs between candidate regions and home,
read off the semantic network (conn edges weighted by fMinCost, one shortest-path search from the
candidates at once), and what the battery affords."""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from explorer.knowledge import RegionCosts, SemanticGraph, TourCosts
from explorer.planning import Robot


def _centroid_distance(graph: SemanticGraph, a: str, b: str) -> float:
    return math.dist(graph.regions[a].centroid, graph.regions[b].centroid)


def network_distances(graph: SemanticGraph, costs: RegionCosts, sources: list[str]) -> tuple[np.ndarray, list[str]]:
    """(len(sources), n) shortest distances, metres, over the conn edges (fMinCost, or the straight line
    between centroids where the mission gave none), and the n region ids they index. A pair the
    network does not connect gets the straight line, a lower bound, so that every tour exists."""
    ids = sorted(graph.regions)
    index = {r: i for i, r in enumerate(ids)}
    rows, cols, weights = [], [], []
    for a, b in graph.edges():
        w = max(costs.edge_cost(graph, a, b), 1e-3)
        rows += [index[a], index[b]]
        cols += [index[b], index[a]]
        weights += [w, w]
    matrix = csr_matrix((weights, (rows, cols)), shape=(len(ids), len(ids)))
    d = np.atleast_2d(dijkstra(matrix, directed=False, indices=[index[s] for s in sources]))
    for i, s in enumerate(sources):
        unreached = ~np.isfinite(d[i])
        for j in np.flatnonzero(unreached):
            d[i, j] = _centroid_distance(graph, s, ids[j])
    return d, ids


def tour_costs(graph: SemanticGraph, costs: RegionCosts, robot: Robot) -> TourCosts:
    """The costs of a tour from where the drone is: between candidates and from each home by the
    network (one search from all candidates serves both); the drone's own way home from its region;
    what the battery affords beyond its reserve (the tour must fit it when it cannot take in all)."""
    home = graph.home_region
    here = graph.robot_region
    searched: dict[tuple[str, ...], tuple[np.ndarray, list[str]]] = {}

    def search(candidates: list[str]) -> tuple[np.ndarray, list[str]]:
        key = tuple(candidates)
        if key not in searched:
            searched[key] = network_distances(graph, costs, candidates)
        return searched[key]

    def between(candidates: list[str]) -> np.ndarray:
        d, ids = search(candidates)
        return d[:, [ids.index(c) for c in candidates]]

    def home_m(candidates: list[str]) -> np.ndarray:
        if home is None:
            return np.zeros(len(candidates))
        d, ids = search(candidates)
        return d[:, ids.index(home)]

    robot_home_m = 0.0
    if home is not None and here is not None and here != home:
        d, ids = network_distances(graph, costs, [here])
        robot_home_m = float(d[0, ids.index(home)])
    afford_m = robot.params.affordable_m(robot.drone.battery_remaining_s, robot.drone.max_speed_mps)
    return TourCosts(between=between, home_m=home_m, robot_home_m=robot_home_m, afford_m=afford_m,
                     home_reserve_fraction=robot.params.home_reserve_fraction)
