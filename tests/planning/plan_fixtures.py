"""Test helpers for the planning tests: box-tunnel meshes, a mapped scene, a hand-built grid map.

`GridMap` is a stand-in with the VoxelMap query interface over a dense numpy grid, for hand-built
maps whose every voxel the test chooses (kept here, never in the package). Clearance is computed as
the real map defines it: Euclidean distance between voxel centres to the nearest non-free voxel
(outside the grid counts as non-free), capped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import open3d as o3d
import trimesh
from scipy import ndimage

from explorer.scene.model import RobotSpec, Scene, SensorSpec

UNKNOWN, FREE, OCCUPIED = 0, 1, 2
FAST_SENSOR = SensorSpec(range_m=10.0, h_res_deg=2.0, v_res_deg=2.0, v_fov_deg=120.0, rate_hz=5.0,
                         noise_std_m=0.005)


def boxes_mesh(boxes: list[tuple[tuple[float, float, float], tuple[float, float, float]]]) -> trimesh.Trimesh:
    """The boundary of the union of axis-aligned boxes (min, max): the walls of a tunnel system."""
    parts = [trimesh.creation.box(bounds=np.array([lo, hi], dtype=float)) for lo, hi in boxes]
    mesh = parts[0] if len(parts) == 1 else trimesh.boolean.union(parts, engine="manifold")
    return mesh


def mesh_scene(name: str, mesh: trimesh.Trimesh, start, radius_m: float = 0.3) -> Scene:
    v = np.asarray(mesh.vertices, dtype=np.float64)
    return Scene(name=name, description="test", vertices=v, faces=np.asarray(mesh.faces, dtype=np.int64),
                 start=np.asarray(start, float), bounds_min=v.min(axis=0) - 0.4,
                 bounds_max=v.max(axis=0) + 0.4,
                 robot=RobotSpec(radius_m=radius_m, max_speed_mps=1.0, endurance_s=900.0), sensor=FAST_SENSOR)


def corridor_scene() -> Scene:
    """An L-shaped corridor 2 m wide, 2.4 m high: 0..12 along x, then 8 m along y."""
    mesh = boxes_mesh([((0, 0, 0), (12, 2, 2.4)), ((10, 0, 0), (12, 10, 2.4))])
    return mesh_scene("corridor", mesh, start=(1.0, 1.0, 1.2))


def tjunction_scene() -> Scene:
    """A T: a 20 m tunnel along x (y 0..2.4) and a 9 m stem along y from its middle."""
    mesh = boxes_mesh([((0, 0, 0), (20, 2.4, 2.4)), ((8.8, 2.0, 0), (11.2, 11, 2.4))])
    return mesh_scene("tjunction", mesh, start=(10.0, 9.5, 1.2))


def map_scene(scene: Scene, scan_points, resolution_m: float = 0.2):
    """A real VoxelMap of `scene` fused from scans at `scan_points` with the real ToFSensor."""
    from explorer.mapping import OccupancyParams, VoxelMap
    from explorer.sim.sensor import ToFSensor

    vmap = VoxelMap(scene.bounds_min, scene.bounds_max, OccupancyParams(resolution_m=resolution_m))
    sensor = ToFSensor(scene, seed=1)
    for p in scan_points:
        vmap.insert_scan(sensor.scan(np.asarray(p, float)))
    return vmap, sensor


def mesh_distance(scene: Scene, points: np.ndarray) -> np.ndarray:
    """(n,) ground-truth distance (metres) from points to the scene's walls."""
    rc = o3d.t.geometry.RaycastingScene()
    rc.add_triangles(o3d.core.Tensor(scene.vertices.astype(np.float32)),
                     o3d.core.Tensor(scene.faces.astype(np.uint32)))
    return rc.compute_distance(o3d.core.Tensor(np.asarray(points, np.float32))).numpy()


class GridMap:
    """A dense stand-in for VoxelMap (queries only): `states` (nx, ny, nz) int8, `origin` (3,)."""

    def __init__(self, states: np.ndarray, resolution_m: float = 0.2, origin=(0.0, 0.0, 0.0),
                 clearance_cap_m: float = 2.0) -> None:
        self.grid = np.asarray(states, dtype=np.int8)
        self.resolution_m = float(resolution_m)
        self.origin = np.asarray(origin, dtype=np.float64)
        self.shape = np.array(self.grid.shape, dtype=np.int64)
        self.cap = clearance_cap_m
        self.refresh()

    def refresh(self) -> None:
        free = np.pad(self.grid == FREE, 1, constant_values=False)
        edt = ndimage.distance_transform_edt(free) * self.resolution_m
        self.clear = np.minimum(edt[1:-1, 1:-1, 1:-1], self.cap).astype(np.float32)
        self.clear[self.grid != FREE] = 0.0

    def world_to_index(self, points):
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        idx = np.floor((p - self.origin) / self.resolution_m).astype(np.int64)
        return idx, np.all((idx >= 0) & (idx < self.shape), axis=1)

    def index_to_world(self, idx):
        return self.origin + (np.asarray(idx, dtype=np.float64).reshape(-1, 3) + 0.5) * self.resolution_m

    def _lookup(self, arr, points, fill):
        idx, inside = self.world_to_index(points)
        out = np.full(len(idx), fill, dtype=arr.dtype)
        i = idx[inside]
        out[inside] = arr[i[:, 0], i[:, 1], i[:, 2]]
        return out

    def states_at(self, points):
        return self._lookup(self.grid, points, OCCUPIED)

    def clearance_at(self, points):
        return self._lookup(self.clear, points, 0.0)

    def _box(self, arr, lo, hi):
        lo = np.maximum(np.asarray(lo, np.int64), 0)
        hi = np.minimum(np.asarray(hi, np.int64), self.shape - 1)
        return arr[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1, lo[2]:hi[2] + 1].copy()

    def dense_states(self, lo, hi):
        return self._box(self.grid, lo, hi)

    def dense_clearance(self, lo, hi):
        return self._box(self.clear, lo, hi)

    def known_index_box(self):
        known = np.argwhere(self.grid != UNKNOWN)
        if not len(known):
            return np.zeros(3, np.int64), np.full(3, -1, np.int64)
        return known.min(axis=0), known.max(axis=0)

    @property
    def free_volume_m3(self) -> float:
        return float((self.grid == FREE).sum()) * self.resolution_m**3

    @property
    def occupied_volume_m3(self) -> float:
        return float((self.grid == OCCUPIED).sum()) * self.resolution_m**3


def room_grid(shape=(60, 40, 15), resolution_m: float = 0.2) -> GridMap:
    """A known free box room with occupied walls one voxel thick."""
    g = np.full(shape, OCCUPIED, np.int8)
    g[1:-1, 1:-1, 1:-1] = FREE
    return GridMap(g, resolution_m)


@dataclass
class FakeCluster:
    """The FrontierCluster fields SetGoal reads."""

    id: int
    voxels: np.ndarray
    centroid: np.ndarray
    obstacle_distance_m: float
    size: int = 1
    opening_width_m: float = 1.0
    direction: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))


def cluster_at(cid: int, vmap, point, obstacle_distance_m: float) -> FakeCluster:
    idx, _ = vmap.world_to_index(np.asarray(point, float)[None])
    return FakeCluster(cid, idx, vmap.index_to_world(idx)[0], obstacle_distance_m)


def network_scan_points(scene: Scene, spacing_m: float = 2.0) -> list[np.ndarray]:
    """Points every `spacing_m` along the tunnels of a procedural scene's network (test set-up only:
    where to take the scans that build the map the planner is tested on)."""
    nodes = {k: np.asarray(v, float) for k, v in scene.network.nodes.items()}
    points = []
    for t in scene.network.tunnels:
        a, b = nodes[t.start], nodes[t.end]
        n = max(int(np.ceil(np.linalg.norm(b - a) / spacing_m)), 1)
        points += [a + (b - a) * i / n for i in range(n + 1)]
    return points
