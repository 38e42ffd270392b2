"""What a viewpoint sees of the coverage target: the scene's sensor cast against the wall mesh, every ray
walked through the ground-truth grid as the drone's map fuses it.

Why walk the rays and not test each voxel's line of sight: the mission's coverage counts the voxels its
map marks free, and the map marks free exactly the voxels its rays cross (`explorer.mapping.voxel_map`:
free along each ray, the end voxel excluded, rays cut at sensor range). Walking the same rays from the
same sensor (range, field of view and angular resolution of `scene.sensor`) counts what the drone
would have seen from that point, nothing more: no noise, no obscurants (the oracle's viewpoints are
feasible, outside every hazard box).

The sets are kept as one CSR structure over viewpoints x target voxels (`VisibilitySets`); target
voxels are numbered 0..n-1 in the row-major order of `np.flatnonzero(target)`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d
from numba import njit

from explorer.log import get_logger
from explorer.scene.model import Scene
from explorer.sim import embree_cast
from explorer.sim.embree_cast import PacketCaster, packet_order
from explorer.sim.sensor import direction_grid_shape, ray_directions

log = get_logger(__name__)


@dataclass
class VisibilitySets:
    """Which target voxels each viewpoint sees: viewpoint v sees `indices[indptr[v]:indptr[v + 1]]`
    (int32 target ordinals, sorted). indptr (n_viewpoints + 1,) int64; n_targets: the universe size."""

    indptr: np.ndarray
    indices: np.ndarray
    n_targets: int

    @property
    def n_viewpoints(self) -> int:
        return int(len(self.indptr) - 1)

    def seen(self, viewpoint: int) -> np.ndarray:
        """(k,) int32 target ordinals seen from `viewpoint`."""
        return self.indices[self.indptr[viewpoint]:self.indptr[viewpoint + 1]]

    def sizes(self) -> np.ndarray:
        """(n_viewpoints,) int64: how many target voxels each viewpoint sees."""
        return np.diff(self.indptr)

    def union(self) -> np.ndarray:
        """(n_targets,) bool: the voxels some viewpoint sees."""
        out = np.zeros(self.n_targets, dtype=bool)
        out[self.indices] = True
        return out


@njit(cache=True, nogil=True)
def _walk_rays(origin, dirs, t_end, grid_origin, res, ordinal, stamp, mark, out, n_out):  # pragma: no cover
    """Append to `out[n_out:]` the target ordinals (ordinal >= 0) of the voxels the rays cross from
    `origin` to origin + dirs * t_end, the end voxel excluded (as the map fuses a ray), each voxel once
    per call (stamp[ordinal] == mark: already listed). Returns the new n_out. Amanatides-Woo stepping."""
    nx, ny, nz = ordinal.shape
    o = np.empty(3)
    c0 = np.empty(3, np.int64)
    for a in range(3):
        o[a] = (origin[a] - grid_origin[a]) / res
        c0[a] = int(np.floor(o[a]))
    step = np.empty(3, np.int64)
    t_max = np.empty(3)
    t_delta = np.empty(3)
    c = np.empty(3, np.int64)
    e = np.empty(3, np.int64)
    for r in range(dirs.shape[0]):
        t_len = t_end[r] / res  # in voxel units
        for a in range(3):
            d = dirs[r, a]
            c[a] = c0[a]
            e[a] = int(np.floor(o[a] + d * t_len))
            if d > 0:
                step[a] = 1
                t_max[a] = (c0[a] + 1 - o[a]) / d
                t_delta[a] = 1.0 / d
            elif d < 0:
                step[a] = -1
                t_max[a] = (o[a] - c0[a]) / -d
                t_delta[a] = -1.0 / d
            else:
                step[a] = 0
                t_max[a] = np.inf
                t_delta[a] = np.inf
        while True:
            if c[0] == e[0] and c[1] == e[1] and c[2] == e[2]:
                break
            if c[0] < 0 or c[1] < 0 or c[2] < 0 or c[0] >= nx or c[1] >= ny or c[2] >= nz:
                break
            k = ordinal[c[0], c[1], c[2]]
            if k >= 0 and stamp[k] != mark:
                stamp[k] = mark
                out[n_out] = k
                n_out += 1
            a = 0
            if t_max[1] < t_max[a]:
                a = 1
            if t_max[2] < t_max[a]:
                a = 2
            if t_max[a] > t_len:
                break
            c[a] += step[a]
            t_max[a] += t_delta[a]
    return n_out


class _Caster:
    """Distances from a point along the sensor's directions to the walls: Embree packets when the
    library loads, else open3d (the same distances, see `explorer.sim.embree_cast`)."""

    def __init__(self, scene: Scene, directions: np.ndarray) -> None:
        vertices = np.ascontiguousarray(scene.vertices, dtype=np.float32)
        faces = np.ascontiguousarray(scene.faces, dtype=np.uint32)
        self._packets: PacketCaster | None = None
        self._scene: o3d.t.geometry.RaycastingScene | None = None
        if embree_cast.available():
            rows, columns = direction_grid_shape(scene.sensor)
            self._packets = PacketCaster(vertices, faces, directions, packet_order(rows, columns))
        else:
            self._scene = o3d.t.geometry.RaycastingScene()
            if len(faces):
                self._scene.add_triangles(o3d.core.Tensor.from_numpy(vertices), o3d.core.Tensor.from_numpy(faces))
            self._rays = np.zeros((len(directions), 6), dtype=np.float32)
            self._rays[:, 3:] = directions

    def cast(self, origin: np.ndarray) -> np.ndarray:
        """(n,) float32 metres to the first wall along each direction (inf: none)."""
        if self._packets is not None:
            return self._packets.cast(origin)
        assert self._scene is not None
        self._rays[:, :3] = origin.astype(np.float32)
        return self._scene.cast_rays(o3d.core.Tensor.from_numpy(self._rays))["t_hit"].numpy()


def target_ordinals(target: np.ndarray) -> np.ndarray:
    """(nx, ny, nz) int32: the ordinal of each target voxel (row-major order), -1 elsewhere."""
    ordinal = np.full(target.shape, -1, dtype=np.int32)
    ordinal[target] = np.arange(int(np.count_nonzero(target)), dtype=np.int32)
    return ordinal


class Visibility:
    """What single points see of `target` ((nx, ny, nz) bool on the grid of `grid_origin` (3,) and
    `resolution_m`) with `scene.sensor`'s rays out to its range. Cost per point: one cast (32,760 rays
    at the default spec, a few ms) and one walk of the rays (a few ms in a tunnel). Not thread-safe."""

    def __init__(self, scene: Scene, target: np.ndarray, grid_origin: np.ndarray, resolution_m: float) -> None:
        directions = ray_directions(scene.sensor)
        self._caster = _Caster(scene, directions)
        self._dirs = directions.astype(np.float64)
        self._ordinal = target_ordinals(target)
        self.n_targets = int(np.count_nonzero(target))
        self._stamp = np.full(max(self.n_targets, 1), -1, dtype=np.int32)
        self._scratch = np.empty(max(self.n_targets, 1), dtype=np.int32)
        self._mark = 0
        self._grid_origin = np.asarray(grid_origin, dtype=np.float64)
        self._res = float(resolution_m)
        self._range_m = np.float32(scene.sensor.range_m)
        self.points_seen = 0

    def seen_from(self, point: np.ndarray) -> np.ndarray:
        """(k,) int32 sorted target ordinals that one noiseless scan from `point` (3,) metres marks free."""
        point = np.asarray(point, dtype=np.float64).reshape(3)
        t_end = np.minimum(self._caster.cast(point), self._range_m).astype(np.float64)
        self._mark += 1
        if self._mark == np.iinfo(np.int32).max:
            self._stamp.fill(-1)
            self._mark = 1
        n = _walk_rays(point, self._dirs, t_end, self._grid_origin, self._res, self._ordinal, self._stamp,
                       self._mark, self._scratch, 0)
        self.points_seen += 1
        return np.sort(self._scratch[:n])


def visibility_sets(vis: Visibility, viewpoints: np.ndarray) -> VisibilitySets:
    """What each of the (n, 3) world `viewpoints` (metres) sees (`Visibility.seen_from`), as one CSR
    structure; memory 4 bytes per (viewpoint, seen voxel)."""
    pieces = [vis.seen_from(p) for p in np.asarray(viewpoints, dtype=np.float64).reshape(-1, 3)]
    indptr = np.zeros(len(pieces) + 1, dtype=np.int64)
    indptr[1:] = np.cumsum([len(p) for p in pieces])
    indices = np.concatenate(pieces) if pieces else np.zeros(0, np.int32)
    log.debug("visibility: %d viewpoints, %.1f target voxels each on average", len(pieces),
              len(indices) / max(1, len(pieces)))
    return VisibilitySets(indptr=indptr, indices=indices.astype(np.int32, copy=False), n_targets=vis.n_targets)
