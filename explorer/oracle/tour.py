"""The shortest closed tour from home through the oracle's viewpoints: OR-Tools' routing solver on the
matrix of travel costs (one vehicle, node 0 = home as the depot).

Why OR-Tools: a travelling-salesman tour over a few hundred nodes is its routing library's home ground,
path-cheapest-arc then guided local search gets within a percent or so of the optimum in a second, and
it is a maintained library rather than a TSP of our own. Costs go in as integer millimetres.

`quick=True` stops at the first local optimum (no metaheuristic, no time limit): the local search over
the viewpoints re-solves the tour often and only needs a good order; the final tour gets the guided
local search and its time limit.
"""

from __future__ import annotations

import numpy as np
from ortools.constraint_solver import pywrapcp, routing_enums_pb2

from explorer.log import get_logger

log = get_logger(__name__)

_MM_PER_M = 1000.0
_UNREACHABLE_MM = 10**12  # a cost no tour can afford: pairs with no path between them


def solve_tour(cost_m: np.ndarray, time_limit_s: float = 1.0, quick: bool = False) -> list[int]:
    """The order of a short closed tour over the nodes of the (n, n) symmetric `cost_m` (metres, inf =
    no path), starting and ending at node 0 (not repeated at the end): [0, a, b, ...]."""
    cost = np.asarray(cost_m, dtype=np.float64)
    n = int(cost.shape[0])
    if cost.shape != (n, n):
        raise ValueError(f"cost matrix must be square, got {cost.shape}")
    if n <= 3:
        return list(range(n))  # every order of at most two other nodes is the same closed tour
    if time_limit_s <= 0:
        raise ValueError(f"tour time limit must be > 0 s, got {time_limit_s}")
    scaled = np.where(np.isfinite(cost), np.rint(cost * _MM_PER_M), _UNREACHABLE_MM).astype(np.int64)
    manager = pywrapcp.RoutingIndexManager(n, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    transit = routing.RegisterTransitMatrix(scaled.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(transit)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    if quick:
        params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GREEDY_DESCENT
    else:
        params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
        params.time_limit.FromMilliseconds(max(1, int(round(time_limit_s * 1000))))
    solution = routing.SolveWithParameters(params)
    if solution is None:
        raise RuntimeError(f"OR-Tools found no tour over {n} nodes")
    order = []
    index = routing.Start(0)
    while not routing.IsEnd(index):
        order.append(manager.IndexToNode(index))
        index = solution.Value(routing.NextVar(index))
    return order


def tour_cost(cost_m: np.ndarray, order: list[int]) -> float:
    """Metres of the closed tour `order` (back to its first node) under `cost_m`."""
    if len(order) < 2:
        return 0.0
    closed = list(order) + [order[0]]
    return float(sum(cost_m[a, b] for a, b in zip(closed[:-1], closed[1:], strict=True)))
