"""Random mine scenes, deterministic per seed: `generate_scene(seed, size) -> dict` (the scene.yaml
content, with a `network:`) and `write_scene(data, folder)`.

The network grows as a tree of roughly axis-aligned tunnels from a portal on the west bound (every
new tunnel keeps clear of the others), then gains loop tunnels between nearby nodes, chambers
(voids), passages too narrow for the drone with a tunnel beyond, hazard boxes over dead-end
branches (flammable gas, fog, dust, smoke; each box starts beyond its branch's entrance), and a
second portal on the east bound when there is room. `large` is about 1 km of tunnels.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from explorer.errors import UserError

SIZES = {  # total tunnel length (m), loops, chambers, narrow passages, hazards
    "small": (150.0, 1, 1, 1, 2),
    "medium": (400.0, 2, 2, 1, 3),
    "large": (1000.0, 5, 4, 3, 6),
}
WIDTH_M, HEIGHT_M, NODE_Z_M = 3.0, 2.6, 1.3
CLEARANCE_M = 7.0  # least distance between the centre lines of tunnels that do not meet
HAZARD_KINDS = ({"gas": "flammable"}, {"vision": "fog"}, {"vision": "dust"}, {"vision": "smoke"})


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (k,) from 2-D point `p` to the k segments a (k, 2) -> b (k, 2)."""
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0, 1)
    return np.linalg.norm(a + ab * t[:, None] - p, axis=1)


def _segment_distances(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (k,) between the 2-D segment p-q and the k segments a-b (0 where they cross)."""
    if len(a) == 0:
        return np.zeros(0)
    d = np.minimum.reduce([
        _point_segment_distance(p, a, b), _point_segment_distance(q, a, b),
        _point_segment_distance_many(a, p, q), _point_segment_distance_many(b, p, q),
    ])

    def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    d1, d2 = cross(q - p, a - p), cross(q - p, b - p)
    d3, d4 = cross(b - a, p - a), cross(b - a, q - a)
    d[(d1 * d2 < 0) & (d3 * d4 < 0)] = 0.0
    return d


def _point_segment_distance_many(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip((points - a) @ ab / max(float(ab @ ab), 1e-12), 0, 1)
    return np.linalg.norm(a + t[:, None] * ab - points, axis=1)


@dataclass
class _Network:
    xy: list[np.ndarray] = field(default_factory=list)
    z: list[float] = field(default_factory=list)
    edges: list[tuple[int, int, float, float]] = field(default_factory=list)  # (u, v, width, height)
    chambers: list[tuple[int, list[float]]] = field(default_factory=list)  # (node, size [x, y, z])

    def touches_chamber(self, points: np.ndarray, margin: float, skip: int | None = None) -> bool:
        """Whether any (k, 2) point lies within `margin` of a chamber footprint (but chamber `skip`)."""
        for i, size in self.chambers:
            if i == skip:
                continue
            half = np.array(size[:2]) / 2 + margin
            if np.any(np.all(np.abs(points - self.xy[i]) <= half, axis=1)):
                return True
        return False

    def degree(self, i: int) -> int:
        return sum(i in (u, v) for u, v, _, _ in self.edges)

    def add_node(self, xy: np.ndarray | list[float], z: float) -> int:
        self.xy.append(np.asarray(xy, dtype=np.float64))
        self.z.append(float(z))
        return len(self.xy) - 1

    def clear_of_others(self, p: np.ndarray, q: np.ndarray, ends: tuple[int, ...], clearance: float) -> bool:
        """Whether segment p-q keeps `clearance` from every tunnel that does not touch the nodes `ends`."""
        others = [(u, v) for u, v, _, _ in self.edges if u not in ends and v not in ends]
        if not others:
            return True
        a = np.array([self.xy[u] for u, _ in others])
        b = np.array([self.xy[v] for _, v in others])
        return bool(np.all(_segment_distances(p, q, a, b) >= clearance))

    def angles_ok(self, i: int, direction: np.ndarray, min_deg: float = 50.0) -> bool:
        for u, v, _, _ in self.edges:
            if i in (u, v):
                other = v if u == i else u
                d = self.xy[other] - self.xy[i]
                cos = float(d @ direction / (np.linalg.norm(d) * np.linalg.norm(direction)))
                if cos > np.cos(np.radians(min_deg)):
                    return False
        return True

    def far_from_nodes(self, p: np.ndarray, distance: float) -> bool:
        return all(np.linalg.norm(p - x) >= distance for x in self.xy)


def _grow_tree(net: _Network, rng: np.random.Generator, target_m: float) -> None:
    root = net.add_node([0.0, 0.0], NODE_Z_M)
    first = net.add_node([12.0, 0.0], NODE_Z_M)
    net.edges.append((root, first, WIDTH_M, HEIGHT_M))
    total = 12.0
    for _ in range(40 * int(target_m)):
        if total >= target_m:
            break
        candidates = [i for i in range(1, len(net.xy)) if net.degree(i) < 3]
        u = candidates[int(rng.integers(len(candidates)))] if rng.random() < 0.5 else candidates[-1]
        heading = np.radians(90.0 * int(rng.integers(4)) + rng.uniform(-12.0, 12.0))
        direction = np.array([np.cos(heading), np.sin(heading)])
        length = float(rng.uniform(10.0, 18.0))
        p, q = net.xy[u], net.xy[u] + direction * length
        if q[0] < 6.0 or not net.far_from_nodes(q, 9.0) or not net.angles_ok(u, direction):
            continue
        if not net.clear_of_others(p, q, (u,), CLEARANCE_M):
            continue
        z = float(np.clip(net.z[u] + rng.uniform(-0.5, 0.5), NODE_Z_M - 1.5, NODE_Z_M + 1.5))
        net.edges.append((u, net.add_node(q, z), WIDTH_M, HEIGHT_M))
        total += length


def _add_loops(net: _Network, rng: np.random.Generator, count: int) -> int:
    pairs = [(i, j) for i in range(1, len(net.xy)) for j in range(i + 1, len(net.xy))
             if 9.0 <= np.linalg.norm(net.xy[i] - net.xy[j]) <= 22.0]
    rng.shuffle(pairs)
    added = 0
    linked = {frozenset((u, v)) for u, v, _, _ in net.edges}
    for i, j in pairs:
        if added >= count:
            break
        if frozenset((i, j)) in linked or net.degree(i) >= 4 or net.degree(j) >= 4:
            continue
        d = net.xy[j] - net.xy[i]
        if not (net.angles_ok(i, d) and net.angles_ok(j, -d)):
            continue
        if not net.clear_of_others(net.xy[i], net.xy[j], (i, j), CLEARANCE_M):
            continue
        others_nodes = [k for k in range(len(net.xy)) if k not in (i, j)]
        if others_nodes and np.min(_point_segment_distance_many(
                np.array([net.xy[k] for k in others_nodes]), net.xy[i], net.xy[j])) < CLEARANCE_M:
            continue
        net.edges.append((i, j, WIDTH_M, HEIGHT_M))
        linked.add(frozenset((i, j)))
        added += 1
    return added


def _leaves(net: _Network) -> list[tuple[int, int]]:
    """(leaf, parent) for every dead end but the root portal."""
    out = []
    for i in range(1, len(net.xy)):
        incident = [(u, v) for u, v, _, _ in net.edges if i in (u, v)]
        if len(incident) == 1:
            u, v = incident[0]
            out.append((i, u if v == i else v))
    return out


def _add_narrow(net: _Network, leaf: int, parent: int) -> bool:
    d = net.xy[leaf] - net.xy[parent]
    d /= np.linalg.norm(d)
    n0 = net.xy[leaf] + d * (WIDTH_M / 2 + 3.0)
    n1 = n0 + d * 9.0
    if not net.far_from_nodes(n1, 9.0) or not net.clear_of_others(net.xy[leaf], n1, (leaf,), CLEARANCE_M):
        return False
    if net.touches_chamber(net.xy[leaf] + (n1 - net.xy[leaf]) * np.linspace(0, 1, 30)[:, None], WIDTH_M):
        return False
    z = net.z[leaf]
    a = net.add_node(n0, z)
    net.edges.append((leaf, a, 0.5, 0.6))
    net.edges.append((a, net.add_node(n1, z), WIDTH_M, HEIGHT_M))
    return True


def _hazard_box(net: _Network, leaf: int, parent: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The box over a dead-end branch beyond its entrance, or None when it would touch another tunnel."""
    p, q = net.xy[parent], net.xy[leaf]
    d = (q - p) / np.linalg.norm(q - p)
    side = np.array([-d[1], d[0]]) * (WIDTH_M / 2 + 0.4)
    a, b = p + d * (WIDTH_M / 2 + 1.5), q + d * (WIDTH_M / 2 + 0.5)
    corners = np.array([a + side, a - side, b + side, b - side])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    z_lo, z_hi = min(net.z[parent], net.z[leaf]), max(net.z[parent], net.z[leaf])
    z = (z_lo - HEIGHT_M / 2 - 0.5, z_hi + HEIGHT_M / 2 + 0.5)
    for u, v, w, _ in net.edges:
        if {u, v} == {parent, leaf}:
            continue
        t = np.linspace(0.0, 1.0, 60)[:, None]
        pts = net.xy[u] + (net.xy[v] - net.xy[u]) * t
        if np.any(np.all((pts >= lo - w / 2 - 0.5) & (pts <= hi + w / 2 + 0.5), axis=1)):
            return None
    box_corners = np.array([[lo[0], lo[1]], [lo[0], hi[1]], [hi[0], lo[1]], [hi[0], hi[1]], (lo + hi) / 2])
    if net.touches_chamber(box_corners, 0.5):
        return None
    return np.array([*lo, z[0]]), np.array([*hi, z[1]])


def _add_east_portal(net: _Network, x_max: float) -> int | None:
    for i in sorted(range(1, len(net.xy)), key=lambda k: -net.xy[k][0]):
        if net.degree(i) >= 3:
            continue
        end = np.array([x_max, net.xy[i][1]])
        if end[0] - net.xy[i][0] < 4.0 or not net.angles_ok(i, end - net.xy[i]):
            continue
        if net.clear_of_others(net.xy[i], end, (i,), CLEARANCE_M):
            j = net.add_node(end, net.z[i])
            net.edges.append((i, j, WIDTH_M, HEIGHT_M))
            return j
    return None


MAX_ATTEMPTS = 30


def generate_scene(seed: int, size: str = "medium", name: str | None = None) -> dict:
    """The scene.yaml content of a random mine, deterministic per (seed, size). Layouts are drawn
    (from sub-seeds of `seed`) until one holds every feature the size asks for; after MAX_ATTEMPTS the
    richest one drawn is kept. `data["features"]` is not part of the format and is removed."""
    if size not in SIZES:
        raise UserError(f"unknown size {size!r}; expected one of: {', '.join(SIZES)}")
    wanted = np.array(SIZES[size][1:])
    best, best_score = None, -1
    for attempt in range(MAX_ATTEMPTS):
        data, counts = _attempt(seed, size, attempt, name)
        got = np.minimum(np.array(counts), wanted)
        score = int(got.sum()) + 100 * int(np.all(got >= 1))
        if score > best_score:
            best, best_score = data, score
        if np.all(got >= wanted):
            break
    assert best is not None
    return best


def _attempt(seed: int, size: str, attempt: int, name: str | None) -> tuple[dict, tuple[int, int, int, int]]:
    target_m, n_loops, n_chambers, n_narrow, n_hazards = SIZES[size]
    rng = np.random.default_rng([seed, list(SIZES).index(size), attempt])
    net = _Network()
    _grow_tree(net, rng, target_m)
    loops = _add_loops(net, rng, n_loops)
    leaves = _leaves(net)
    order = rng.permutation(len(leaves))
    leaves = [leaves[k] for k in order]
    net.chambers = _pick_chambers(net, rng, n_chambers)
    chambers = net.chambers
    narrow: list[int] = []
    for leaf, parent in leaves:
        if len(narrow) < n_narrow and _add_narrow(net, leaf, parent):
            narrow.append(leaf)
    hazards: list[dict] = []
    for leaf, parent in leaves:
        if leaf in narrow or len(hazards) >= n_hazards:
            continue
        box = _hazard_box(net, leaf, parent)
        if box is not None:
            kind = HAZARD_KINDS[len(hazards) % len(HAZARD_KINDS)]
            box_yaml = {"min": _r(box[0]), "max": _r(box[1])}
            hazards.append({"name": f"hazard-{len(hazards)}", "box": box_yaml, **kind})
    xy = np.array(net.xy)
    lo = np.array([0.0, xy[:, 1].min() - 10.0])
    x_max = float(xy[:, 0].max() + 10.0)
    _add_east_portal(net, x_max)
    xy, z = np.array(net.xy), np.array(net.z)
    bounds_min = [0.0, float(lo[1]), float(z.min() - HEIGHT_M / 2 - 0.5)]
    bounds_max = [x_max, float(xy[:, 1].max() + 10.0), float(z.max() + 6.0)]
    start_z = NODE_Z_M + (net.z[1] - NODE_Z_M) * 3.0 / 12.0
    length = sum(float(np.linalg.norm(net.xy[u] - net.xy[v])) for u, v, w, _ in net.edges if w >= 1.0)
    return {
        "name": name or f"generated-{size}-{seed}",
        "description": f"Random {size} mine (seed {seed}): {length:.0f} m of tunnels, {loops} loops, "
                       f"{len(chambers)} chambers, {len(narrow)} narrow passages, {len(hazards)} hazards",
        "network": {
            "seed": int(seed),
            "nodes": {f"n{i}": [*_r(net.xy[i]), round(net.z[i], 2)] for i in range(len(net.xy))},
            "tunnels": [{"from": f"n{u}", "to": f"n{v}", "width": w, "height": h}
                        for u, v, w, h in net.edges],
            "chambers": [{"at": f"n{i}", "size": s} for i, s in chambers],
            "roughness": 0.12,
        },
        "start": [3.0, 0.0, round(start_z, 2)],
        "bounds": {"min": _r(bounds_min), "max": _r(bounds_max)},
        "hazards": hazards,
        "robot": {"radius": 0.3, "max_speed_mps": 1.0, "endurance_s": 900 if size != "large" else 3600},
        "missions": {"unlimited": {"budget_s": None}, "budget-470": {"budget_s": 470}},
    }, (loops, len(chambers), len(narrow), len(hazards))


def _pick_chambers(net: _Network, rng: np.random.Generator, count: int) -> list[tuple[int, list[float]]]:
    """Chambers at junction or bend nodes whose footprint keeps clear of the tunnels not at that node."""
    chosen: list[tuple[int, list[float]]] = []
    for i in rng.permutation(np.arange(2, len(net.xy))):
        i = int(i)
        if len(chosen) >= count or net.degree(i) < 2:
            continue
        size = [round(float(rng.uniform(8, 12)), 1), round(float(rng.uniform(7, 10)), 1),
                round(float(rng.uniform(3.5, 5.0)), 1)]
        reach = np.hypot(size[0], size[1]) / 2 + WIDTH_M
        others = [(u, v) for u, v, _, _ in net.edges if i not in (u, v)]
        a = np.array([net.xy[u] for u, _ in others]).reshape(-1, 2)
        b = np.array([net.xy[v] for _, v in others]).reshape(-1, 2)
        if len(a) and _point_segment_distance(net.xy[i], a, b).min() < reach:
            continue
        if any(np.linalg.norm(net.xy[i] - net.xy[j]) < reach + 6 for j, _ in chosen):
            continue
        chosen.append((i, size))
    return chosen


def _r(values) -> list[float]:
    return [round(float(v), 2) for v in values]


def write_scene(data: dict, folder: str | Path) -> Path:
    """Write `data` as `folder/scene.yaml` (the folder is created); returns the yaml's path."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "scene.yaml"
        path.write_text("# Generated by `explorer scene generate`\n"
                        + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120))
    except OSError as exc:
        raise UserError(f"cannot write scene to {folder}: {exc}") from None
    return path
