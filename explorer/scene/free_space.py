"""Where the free space of a wall mesh is: a roomy start inside it, and where it leaks to the bounds.

Both work on a coarse voxel grid over the bounds (at most `max_voxels` voxels, edge >= `finest_m`) with
the distance from each voxel centre to the mesh (open3d). Neither needs a closed mesh:

- **Enclosed**: a point is inside the space when of the rays cast from it in the 26 directions of a
  cube's faces, edges and corners, the ones straight up and straight down hit the mesh and at most
  `ESCAPING_RAYS` others miss it: the two along the axis of an open tube (a tunnel tile, a section cut
  from a world) may escape. Outside a tunnel's shell (a tile has no rock around it) or above an open
  pit, the ray up or many others escape. And most of the surfaces hit must face the point (a wall
  seen from the space it bounds): inside a closed solid (a rock pile that blocks a tunnel) every ray
  hits, but the back of the faces. A mesh whose faces all point the other way has no start that way;
  then the facing is not asked.
- **Roomy start**: the enclosed voxel centre of largest wall distance (of those within half a voxel of
  it, the one nearest to the grid's centre); the drone starts in the middle of the largest space.
- **Leak**: the free voxels (farther than half a voxel diagonal from the mesh, so a step between two of
  them cannot cross a wall) connected to the start's voxel; where they touch the grid's outer layer the
  free space reaches the bounds. Each such opening is reported with its centre, its side of the bounds
  and its area.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d
from scipy import ndimage

from explorer.scene.mesh_import import grid_resolution

ESCAPING_RAYS = 2  # of 26; see the module docstring
_SIX = ndimage.generate_binary_structure(3, 1)
SIDES = ("x min", "x max", "y min", "y max", "z min", "z max")


@dataclass(frozen=True)
class Opening:
    """Where free space connected to the start reaches the bounds: `centre` (3,) metres, `side` one of
    SIDES, `area_m2` the area of the bounds it touches there."""

    centre: np.ndarray
    side: str
    area_m2: float

    def describe(self) -> str:
        c = ", ".join(f"{v:.1f}" for v in self.centre)
        return f"[{c}] on the {self.side} side ({self.area_m2:.1f} m2)"


@dataclass
class FreeSpaceGrid:
    """The coarse grid: `origin` (3,) metres, `resolution_m`, `distance_m` (nx, ny, nz) float32 distance
    from each voxel centre to the mesh."""

    origin: np.ndarray
    resolution_m: float
    distance_m: np.ndarray

    def centres(self, idx: np.ndarray) -> np.ndarray:
        return self.origin + (np.asarray(idx, dtype=np.float64) + 0.5) * self.resolution_m

    def index_of(self, point: np.ndarray) -> tuple[int, int, int]:
        idx = np.floor((np.asarray(point, dtype=np.float64) - self.origin) / self.resolution_m).astype(np.int64)
        idx = np.clip(idx, 0, np.array(self.distance_m.shape) - 1)
        return int(idx[0]), int(idx[1]), int(idx[2])


def raycasting_scene(vertices: np.ndarray, faces: np.ndarray) -> o3d.t.geometry.RaycastingScene:
    rc = o3d.t.geometry.RaycastingScene()
    rc.add_triangles(o3d.core.Tensor.from_numpy(np.ascontiguousarray(vertices, dtype=np.float32)),
                     o3d.core.Tensor.from_numpy(np.ascontiguousarray(faces, dtype=np.uint32)))
    return rc


def distance_grid(rc: o3d.t.geometry.RaycastingScene, lo: np.ndarray, hi: np.ndarray, max_voxels: int = 1_000_000,
                  finest_m: float = 0.2) -> FreeSpaceGrid:
    """Distances to the mesh at the centres of a grid over lo..hi (see the module docstring)."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    res = grid_resolution(lo, hi, max_voxels, finest_m)
    shape = np.maximum(np.ceil((hi - lo) / res).astype(np.int64), 1)
    axes = [lo[a] + (np.arange(shape[a]) + 0.5) * res for a in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3).astype(np.float32)
    dist = np.empty(len(pts), dtype=np.float32)
    step = 1_000_000
    for i in range(0, len(pts), step):
        dist[i:i + step] = rc.compute_distance(o3d.core.Tensor.from_numpy(pts[i:i + step])).numpy()
    return FreeSpaceGrid(origin=lo, resolution_m=res, distance_m=dist.reshape(tuple(shape)))


def _directions() -> np.ndarray:
    d = np.stack(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing="ij"), axis=-1).reshape(-1, 3)
    d = d[np.any(d != 0, axis=1)].astype(np.float64)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def enclosed(rc: o3d.t.geometry.RaycastingScene, points: np.ndarray, facing: bool = True) -> np.ndarray:
    """(n,) bool: which (n, 3) points the mesh encloses (see the module docstring); `facing`: and most
    of the faces hit face the point."""
    dirs = _directions()
    p = np.asarray(points, dtype=np.float64)
    rays = np.hstack([np.repeat(p, len(dirs), axis=0), np.tile(dirs, (len(p), 1))]).astype(np.float32)
    cast = rc.cast_rays(o3d.core.Tensor.from_numpy(rays))
    hit = np.isfinite(cast["t_hit"].numpy()).reshape(len(p), len(dirs))
    vertical = (np.abs(dirs[:, 2]) > 0.999)
    inside = hit[:, vertical].all(axis=1) & ((~hit).sum(axis=1) <= ESCAPING_RAYS)
    if facing:
        towards = np.einsum("ij,ij->i", cast["primitive_normals"].numpy(), rays[:, 3:]) < 0
        front = (towards.reshape(len(p), len(dirs)) & hit).sum(axis=1)
        inside &= 2 * front > hit.sum(axis=1)
    return inside


def roomy_start(rc: o3d.t.geometry.RaycastingScene, grid: FreeSpaceGrid, min_clearance_m: float,
                batch: int = 32768, max_ties: int = 200_000) -> tuple[np.ndarray, float] | None:
    """`roomy_start_facing` with the faces asked to face the start, else (a mesh whose faces all point
    away) without."""
    found = roomy_start_facing(rc, grid, min_clearance_m, True, batch, max_ties)
    return found if found is not None else roomy_start_facing(rc, grid, min_clearance_m, False, batch, max_ties)


def roomy_start_facing(rc: o3d.t.geometry.RaycastingScene, grid: FreeSpaceGrid, min_clearance_m: float,
                       facing: bool, batch: int = 32768, max_ties: int = 200_000) -> tuple[np.ndarray, float] | None:
    """The enclosed voxel centre of largest distance to the mesh, at least `min_clearance_m` from it, and
    that distance (metres); None when no voxel qualifies. Of the enclosed centres within half a voxel of
    the largest distance (a room's mid-plane is all equally roomy), the one nearest to the grid's centre."""
    flat = grid.distance_m.ravel()
    candidates = np.flatnonzero(flat >= min_clearance_m)
    if not len(candidates):
        return None
    order = candidates[np.argsort(-flat[candidates], kind="stable")]
    best: int | None = None
    for i in range(0, len(order), batch):
        chunk = order[i:i + batch]
        inside = enclosed(rc, grid.centres(np.column_stack(np.unravel_index(chunk, grid.distance_m.shape))), facing)
        if inside.any():
            best = int(chunk[int(np.flatnonzero(inside)[0])])
            break
    if best is None:
        return None
    best_m = float(flat[best])
    window = order[(flat[order] >= best_m - grid.resolution_m / 2) & (flat[order] <= best_m)][:max_ties]
    pts = grid.centres(np.column_stack(np.unravel_index(window, grid.distance_m.shape)))
    keep = enclosed(rc, pts, facing)
    pts, window = pts[keep], window[keep]
    if not len(window):
        return grid.centres(np.array(np.unravel_index(best, grid.distance_m.shape))), best_m
    middle = grid.origin + np.array(grid.distance_m.shape) * grid.resolution_m / 2
    pick = int(np.argmin(np.linalg.norm(pts - middle, axis=1)))
    return pts[pick], float(flat[window[pick]])


def openings(grid: FreeSpaceGrid, start: np.ndarray) -> list[Opening]:
    """Where the free space connected to `start` reaches the grid's outer layer, largest first."""
    free = grid.distance_m > grid.resolution_m * np.sqrt(3.0) / 2.0
    seed = grid.index_of(start)
    if not free[seed]:
        return []
    labels, _ = ndimage.label(free, structure=_SIX)
    connected = labels == labels[seed]
    found: list[Opening] = []
    face_area = grid.resolution_m ** 2
    for axis in range(3):
        for end, side in ((0, SIDES[2 * axis]), (-1, SIDES[2 * axis + 1])):
            layer = np.take(connected, end if end == 0 else connected.shape[axis] - 1, axis=axis)
            if not layer.any():
                continue
            parts, n = ndimage.label(layer)
            for k in range(1, n + 1):
                cells = np.argwhere(parts == k)
                idx = np.insert(cells.astype(np.float64), axis, 0 if end == 0 else connected.shape[axis] - 1, axis=1)
                centre = grid.centres(idx).mean(axis=0)
                centre[axis] = grid.origin[axis] + (0 if end == 0 else connected.shape[axis]) * grid.resolution_m
                found.append(Opening(centre=centre, side=side, area_m2=len(cells) * face_area))
    return sorted(found, key=lambda o: -o.area_m2)
