"""The scripted flight the benchmark scripts share: scan positions along a depth-first walk of a
procedural scene's tunnel network, from the node nearest the start (tunnels narrower than
`min_width_m` are not flown). Not a mission: a fixed, repeatable path for timing the map parts."""

from __future__ import annotations

import numpy as np


def _network(scene, min_width_m: float) -> tuple[dict[str, np.ndarray], dict[str, list[str]], str]:
    net = scene.network
    nodes = {k: np.asarray(v, float) for k, v in net.nodes.items()}
    adj: dict[str, list[str]] = {k: [] for k in nodes}
    for t in net.tunnels:
        if t.width_m >= min_width_m:
            adj[t.start].append(t.end)
            adj[t.end].append(t.start)
    start = np.asarray(scene.start, float)
    root = min(nodes, key=lambda k: np.linalg.norm(nodes[k] - start))
    return nodes, adj, root


def flight_positions(scene, step_m: float, min_width_m: float = 1.0, fly_back: bool = True) -> np.ndarray:
    """(k, 3) scan positions. `fly_back`: the drone flies back along a dead end's tunnel as a real one
    would, a scan every `step_m` of the whole path; otherwise each tunnel is scanned once, every
    `step_m` along it (at least one step), and the walk back is not re-scanned."""
    nodes, adj, root = _network(scene, min_width_m)
    start = np.asarray(scene.start, float)
    seen: set[frozenset[str]] = set()
    waypoints = [start, nodes[root]]
    points = [start]

    def walk(a: str) -> None:
        for b in adj[a]:
            if frozenset((a, b)) in seen:
                continue
            seen.add(frozenset((a, b)))
            pa, pb = nodes[a], nodes[b]
            waypoints.append(pb)
            k = max(1, int(np.ceil(np.linalg.norm(pb - pa) / step_m)))
            points.extend(pa + (pb - pa) * t for t in np.linspace(0, 1, k + 1)[1:])
            walk(b)
            waypoints.append(pa)

    walk(root)
    if not fly_back:
        return np.asarray(points)
    way = np.asarray(waypoints)
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(way, axis=0), axis=1))])
    at = np.arange(0.0, along[-1], step_m)
    return np.stack([np.interp(at, along, way[:, k]) for k in range(3)], axis=1)
