"""Openings: frontier clusters that look out of the known space (NewEntry's first sight of a region).

A frontier cluster is an opening when the space behind it (along its direction, towards the unknown)
is unknown and it is wide enough to be a passage rather than a speck of unseen wall; its width is
measured from the map as twice the largest distance from its voxels to an occupied voxel (unknown
space does not narrow an opening, walls do). Nearby openings in the same region are one opening.
`OpeningWidths` reuses the width of a cluster from one update to the next where the map did not
change near it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numba
import numpy as np

from explorer.mapping import OCCUPIED, UNKNOWN, squared_edt_kernel
from explorer.regions.changes import ChangeMap

_FACES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], np.int64)


class ClusterLike(Protocol):
    """What the region code reads of a FrontierCluster: `voxels` (k, 3) int64 map indices."""

    id: int
    voxels: np.ndarray


@dataclass
class Opening:
    """A group of frontier clusters looking out of region `parent_label` (a label of the current
    segmentation, 0 if none). position/direction/probe: (3,) float64, metres, world frame; the probe
    is a point behind the opening, in the unknown, whose state later tells what the opening led to."""

    cluster_ids: list[int]
    position: np.ndarray
    direction: np.ndarray
    probe: np.ndarray
    width_m: float
    parent_label: int
    n_voxels: int


def opening_direction(fine: np.ndarray, lo: np.ndarray, voxels: np.ndarray) -> np.ndarray:
    """Direction towards the unknown ((3,) unit, 0 if none) of one cluster: the mean of its voxels'
    face neighbours that are unknown (a neighbour outside `fine` counts as unknown; voxels outside
    `fine` are skipped). fine: dense states whose [0, 0, 0] is map index `lo`; voxels: (k, 3) map
    indices. Compiled count (the sum is of integers, so exact); normalised in numpy."""
    direction = np.zeros(3)
    if len(voxels) == 0:
        return direction
    _direction_counts_nb(np.ascontiguousarray(fine, np.int8), np.asarray(lo, np.int64),
                         np.ascontiguousarray(voxels, np.int64), _FACES, direction)
    norm = np.linalg.norm(direction)
    return direction / norm if norm > 0 else direction


@numba.njit(cache=True)
def _direction_counts_nb(fine, lo, voxels, faces, out):  # pragma: no cover - compiled
    nx, ny, nz = fine.shape
    for q in range(voxels.shape[0]):
        i, j, k = voxels[q, 0] - lo[0], voxels[q, 1] - lo[1], voxels[q, 2] - lo[2]
        if i < 0 or j < 0 or k < 0 or i >= nx or j >= ny or k >= nz:
            continue
        for d in range(6):
            a, b, c = i + faces[d, 0], j + faces[d, 1], k + faces[d, 2]
            if a < 0 or b < 0 or c < 0 or a >= nx or b >= ny or c >= nz or fine[a, b, c] == UNKNOWN:
                out[0] += faces[d, 0]
                out[1] += faces[d, 1]
                out[2] += faces[d, 2]


def opening_width(fine: np.ndarray, lo: np.ndarray, voxels: np.ndarray, resolution_m: float,
                  margin_vox: int) -> float:
    """Width in metres of one cluster: twice the largest distance from its voxels to an occupied voxel
    within `margin_vox` of its bounding box (unknown space does not narrow an opening)."""
    local = voxels - lo
    shape = np.asarray(fine.shape)
    local = local[np.all((local >= 0) & (local < shape), axis=1)]
    if len(local) == 0:
        return 0.0
    a = np.maximum(local.min(axis=0) - margin_vox, 0)
    b = np.minimum(local.max(axis=0) + margin_vox + 1, shape)
    window = np.ascontiguousarray(fine[a[0]:b[0], a[1]:b[1], a[2]:b[2]] != OCCUPIED)
    big = float(sum(window.shape)) ** 2
    sq = squared_edt_kernel(window, big)[tuple((local - a).T)]
    return 2.0 * float(np.sqrt(min(float(sq.max()), big))) * resolution_m


class OpeningWidths:
    """`opening_width` of the clusters of one tracker update, reused for a cluster seen at the previous
    update when nothing changed near it (`changes`: the tracker's ChangeMap, updated before). `start`
    before an update measures its openings (`measure`, which stands in for `opening_width`), `finish`
    after: what that update measured is what the next one may reuse. Keys: a cluster's size, first and
    last voxel and voxel sum; values: widths in metres."""

    def __init__(self, changes: ChangeMap) -> None:
        self._changes = changes
        self._cache: dict[tuple, float] = {}
        self._seen: dict[tuple, float] = {}

    def start(self) -> None:
        self._seen = {}

    def finish(self) -> None:
        self._cache = self._seen

    def measure(self, fine: np.ndarray, lo: np.ndarray, voxels: np.ndarray, resolution_m: float,
                margin_vox: int) -> float:
        """`opening_width`, reused for a cluster seen before when nothing changed near it."""
        key = (len(voxels), tuple(voxels[0]), tuple(voxels[-1]), tuple(voxels.sum(axis=0)))
        vlo, vhi = voxels.min(axis=0) - lo, voxels.max(axis=0) - lo
        centre = (vlo + vhi) / 2.0
        reach = (margin_vox + 1) * resolution_m + 0.5 * float(np.linalg.norm(vhi - vlo)) * resolution_m
        hit = self._cache.get(key)
        if hit is not None and not self._changes.changed_near(centre[None], reach)[0]:
            self._seen[key] = hit
            return hit
        out = opening_width(fine, lo, voxels, resolution_m, margin_vox)
        self._seen[key] = out
        return out


def opening_geometry(fine: np.ndarray, lo: np.ndarray, voxels: np.ndarray,
                     resolution_m: float, margin_vox: int) -> tuple[np.ndarray, float]:
    """Direction towards the unknown ((3,) unit, 0 if none) and width in metres of one cluster.

    fine: dense states whose [0, 0, 0] is map index `lo`; voxels: (k, 3) map indices."""
    return opening_direction(fine, lo, voxels), opening_width(fine, lo, voxels, resolution_m, margin_vox)


def find_openings(clusters: list[ClusterLike], fine: np.ndarray, lo: np.ndarray, resolution_m: float,
                  origin: np.ndarray, labels_of, state_at, min_width_m: float, merge_m: float,
                  probe_m: float, max_vertical: float = 0.7, axis_of=None, geometry=None,
                  direction_of=None) -> list[Opening]:
    """Openings among `clusters`.

    fine/lo: dense fine states of the known box and its map index offset; origin: (3,) world
    position of map index 0's corner; `labels_of(points (n,3))
    -> (n,) int` the segmentation label at world points (0 if none); `state_at(points) -> (n,) int8`
    map states. Clusters narrower than `min_width_m` or whose probe (`probe_m` behind the centroid)
    is not unknown are not openings, nor those looking up or down (|direction z| > `max_vertical`:
    the sensor's blind cones above and below the drone, not passages); openings closer than `merge_m`
    in the same label are merged. `axis_of(point (3,)) -> (3,) unit | None`: the local passage axis
    (None where the space is not elongated); in a passage only openings looking along it count, a
    frontier on a side wall is a patch the sensor missed, not an exit. `geometry`: stands in for
    `opening_width` (same arguments; a caching wrapper), `direction_of` for `opening_direction`."""
    width_of = geometry or opening_width
    direction_of = direction_of or opening_direction
    margin = int(np.ceil(1.5 / resolution_m))
    found: list[Opening] = []
    for c in clusters:
        vox = np.asarray(c.voxels, np.int64)
        if len(vox) == 0:
            continue
        direction = direction_of(fine, lo, vox)
        if not direction.any() or abs(direction[2]) > max_vertical:
            continue
        centre = (vox.mean(axis=0) + 0.5) * resolution_m + origin
        probe = centre + direction * probe_m
        if state_at(probe[None])[0] != UNKNOWN:  # one map lookup: before the passage axis's PCA
            continue
        axis = axis_of(centre) if axis_of is not None else None
        if axis is not None and abs(float(direction @ axis)) < 0.6:
            continue
        width = width_of(fine, lo, vox, resolution_m, margin)
        if width < min_width_m:
            continue
        parent = int(labels_of(centre[None])[0])
        found.append(Opening([int(c.id)], centre, direction, probe, width, parent, len(vox)))
    return _merge_close(found, merge_m)


def _merge_close(openings: list[Opening], merge_m: float) -> list[Opening]:
    merged: list[Opening] = []
    for o in sorted(openings, key=lambda o: -o.n_voxels):
        for m in merged:
            if m.parent_label == o.parent_label and np.linalg.norm(m.position - o.position) <= merge_m:
                n = m.n_voxels + o.n_voxels
                m.position = (m.position * m.n_voxels + o.position * o.n_voxels) / n
                d = m.direction * m.n_voxels + o.direction * o.n_voxels
                m.direction = d / max(np.linalg.norm(d), 1e-9)
                m.width_m = max(m.width_m, o.width_m)
                m.cluster_ids += o.cluster_ids
                m.n_voxels = n
                break
        else:
            merged.append(o)
    return merged
