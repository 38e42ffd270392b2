"""EvalRgn by ray casting (section III of the paper): the shape of the free space around a point.

A point in free space is classified by casting a horizontal ring of rays in the voxel grid. The
directions whose rays run free for about twice the local tunnel half-width are grouped into
connected arcs on the ring: one arc is a dead end, two a tunnel, three or more a junction. A point
whose rays mostly run free far (``void_radius_m``) is inside open space, a ``void`` (a chamber).
`eval_point` classifies one point; the segmentation (segment.py) classifies every ridge voxel at
once (`cast_ring`, `classify_codes`). `SHAPE_TYPE` (types.py) turns a shape into the paper's
region type.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from explorer.mapping import FREE, UNKNOWN
from explorer.regions.types import Shape


@dataclass(frozen=True)
class RingParams:
    """Ray-ring classification. `n_rays` horizontal rays; a direction is free when its ray runs
    `ring_factor` x the local half-width (at least `min_ring_m`); arcs narrower than
    `min_arc_deg` are wall gaps, not exits; a point is in a void when a share `void_fraction` of
    the rays run free for `void_radius_m` (its openness); a void grows over the connected free space
    whose openness is at least `void_weak_fraction` (hysteresis, so that a whole chamber is one
    void and not only its middle)."""

    n_rays: int = 72
    ring_factor: float = 2.0
    min_ring_m: float = 1.0
    min_arc_deg: float = 30.0
    void_radius_m: float = 4.0
    void_fraction: float = 0.6
    void_weak_fraction: float = 0.35

    @property
    def cast_range_m(self) -> float:
        """How far the rays are cast: enough for the void test and for tunnels up to 5 m wide."""
        return max(self.void_radius_m, self.min_ring_m) * 1.5


def ring_directions(n_rays: int) -> np.ndarray:
    """(n_rays, 3) float64 unit vectors in the horizontal plane, evenly spaced, starting along +x."""
    a = np.arange(n_rays) * (2.0 * np.pi / n_rays)
    return np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)


@numba.njit(cache=True)
def _march(states, cells, dirs, max_cells):  # pragma: no cover - compiled
    m, k = cells.shape[0], dirs.shape[0]
    dist = np.empty((m, k), np.float32)
    stop = np.empty((m, k), np.int8)
    nx, ny, nz = states.shape
    step = 0.5
    for i in range(m):
        cx, cy, cz = cells[i, 0] + 0.5, cells[i, 1] + 0.5, cells[i, 2] + 0.5
        for j in range(k):
            t = 0.0
            s = FREE
            while t < max_cells:
                t += step
                x = int(np.floor(cx + dirs[j, 0] * t))
                y = int(np.floor(cy + dirs[j, 1] * t))
                z = int(np.floor(cz + dirs[j, 2] * t))
                if x < 0 or y < 0 or z < 0 or x >= nx or y >= ny or z >= nz:
                    s = UNKNOWN
                    break
                v = states[x, y, z]
                if v != FREE:
                    s = v
                    break
            dist[i, j] = min(t, max_cells)
            stop[i, j] = s
    return dist, stop


def cast_ring(states: np.ndarray, cells: np.ndarray, n_rays: int, max_range_m: float,
              resolution_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal ray rings from voxel centres.

    states: (nx, ny, nz) int8 grid; cells: (m, 3) int64 indices into it. Returns dist (m, n_rays)
    float32 metres to the first non-free voxel (capped at `max_range_m`) and its state (m, n_rays)
    int8 (FREE when the ray ran the whole range; outside the grid counts as UNKNOWN)."""
    dirs = ring_directions(n_rays)
    if len(cells) == 0:
        return np.zeros((0, n_rays), np.float32), np.zeros((0, n_rays), np.int8)
    dist, stop = _march(np.ascontiguousarray(states, dtype=np.int8), np.ascontiguousarray(cells, np.int64),
                        dirs, float(max_range_m / resolution_m))
    return dist * np.float32(resolution_m), stop


def count_arcs(free: np.ndarray, min_arc_rays: int) -> int:
    """Number of circular runs of True in `free` ((k,) bool) at least `min_arc_rays` long; an all-True
    ring counts as 0 arcs (open all round)."""
    return int(_count_arcs_nb(np.ascontiguousarray(free, np.bool_), int(min_arc_rays)))


def openness(dist: np.ndarray, params: RingParams) -> np.ndarray:
    """(m,) float: share of each ring's rays ((m, k) metres) that run free for `void_radius_m`."""
    return (dist >= params.void_radius_m - 1e-3).mean(axis=1)


@numba.njit(cache=True)
def _count_arcs_nb(free, min_arc):  # pragma: no cover - compiled
    k = free.shape[0]
    start = -1
    for j in range(k):
        if not free[j]:
            start = j
            break
    if start < 0:
        return 0
    n = 0
    run = 0
    for step in range(1, k + 1):  # walk once round the ring from the blocked ray `start`
        if free[(start + step) % k]:
            run += 1
        else:
            if run >= min_arc:
                n += 1
            run = 0
    return n


@numba.njit(cache=True)
def _classify_nb(dist, ring, is_void, min_arc):  # pragma: no cover - compiled
    m, k = dist.shape
    out = np.empty(m, np.int8)
    free = np.empty(k, np.bool_)
    for i in range(m):
        if is_void[i]:
            out[i] = 4
            continue
        all_free = True
        for j in range(k):
            free[j] = dist[i, j] >= ring[i] - 1e-3
            all_free = all_free and free[j]
        n = _count_arcs_nb(free, min_arc)
        if n == 0:
            out[i] = 4 if all_free else 1
        elif n == 1:
            out[i] = 1
        elif n == 2:
            out[i] = 2
        else:
            out[i] = 3
    return out


SHAPE_CODES = {1: Shape.DEAD_END, 2: Shape.TUNNEL, 3: Shape.JUNCTION, 4: Shape.CHAMBER}


def classify_codes(dist: np.ndarray, params: RingParams, half_width_m: np.ndarray | None = None) -> np.ndarray:
    """(m,) int8 shape codes (1 dead end, 2 tunnel, 3 junction, 4 chamber; `SHAPE_CODES`) of the ring
    centres from their ray distances ((m, k) metres): see `classify_rings`. Compiled; ~0.1 us a ring."""
    k = dist.shape[1]
    min_arc = max(1, int(np.ceil(params.min_arc_deg / (360.0 / k))))
    if half_width_m is None:
        half_width_m = np.percentile(dist, 10, axis=1) if len(dist) else np.zeros(0)
    ring = np.clip(params.ring_factor * np.asarray(half_width_m, np.float64), params.min_ring_m,
                   params.cast_range_m)
    is_void = openness(dist, params) >= params.void_fraction
    return _classify_nb(np.ascontiguousarray(dist, np.float32), ring, is_void, min_arc)


def classify_rings(dist: np.ndarray, stop: np.ndarray, params: RingParams,
                   half_width_m: np.ndarray | None = None) -> list[Shape]:
    """The shape at each ring centre from its ray distances ((m, k) metres) and stop states.

    `half_width_m` ((m,) metres) is the local tunnel half-width, best the widest clearance within a
    metre or so (so that a point near a dead-end wall still sees the tunnel's scale); by default the
    10th percentile of the ray distances. A ray stopped by unknown space counts as blocked: an exit
    counts once the sensor has seen into it (before that, its frontier stands for it)."""
    return [SHAPE_CODES[int(c)] for c in classify_codes(dist, params, half_width_m)]


def eval_point(states: np.ndarray, cell: np.ndarray, resolution_m: float,
               params: RingParams = RingParams(), half_width_m: float | None = None) -> Shape:
    """EvalRgn at one voxel `cell` ((3,) int) of the dense `states` grid: its shape by ray casting."""
    dist, stop = cast_ring(states, np.asarray(cell, np.int64).reshape(1, 3), params.n_rays,
                           params.cast_range_m, resolution_m)
    half = None if half_width_m is None else np.array([half_width_m])
    return classify_rings(dist, stop, params, half)[0]
