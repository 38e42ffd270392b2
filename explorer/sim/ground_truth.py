"""Ground truth of a scene, for scoring only: which free space the robot can reach and which of it is
feasible. Nothing the drone decides may read this module.

Robot-aware: a robot centre counts only where the drone may fly it, at least the flight clearance `c`
from every wall: the robot's radius plus the margins its planner keeps (`flight_clearance_m`, the same
sum as `explorer.planning.validity.ValidityChecker.required_clearance_m`: radius + safety margin + half
a map voxel). A crevice the sphere would fit but the planner never enters is not counted as space to
explore; only the part of it within reach of a flyable centre is.

Method (resolution `res`, default 0.2 m, flight clearance `c`), on the voxel grid over the scene bounds:
1. The distance from each voxel centre to the wall mesh (open3d `compute_distance`), evaluated
   coarse-to-fine: a 1.6 m cell whose centre distance decides all of its voxels is not refined
   (the distance is 1-Lipschitz), so only voxels near walls are queried one by one. Each voxel is
   classed CLEAR (distance >= c: a robot centre may be flown there), NEAR (res/2 < distance < c) or
   WALL (<= res/2).
2. Reachable robot centres: the 6-connected component of CLEAR voxels that holds `start`.
   No signed distance is used (meshes may be open); walls stop the flood because they are WALL.
3. Reachable free space = the swept free space: voxels within `c + 2 res` of a reachable centre that
   lie inside the walls. "Inside" is the 6-connected component of NEAR/CLEAR voxels holding `start`
   (a step between two voxels farther than res/2 from every wall cannot cross one), plus the WALL
   voxels next to it whose centre a ray from that neighbour reaches without crossing a wall. The extra
   `2 res` over the clearance makes up for the grid quantising the reachable centres; a closed box
   gives its volume within about 1 %.
4. Feasible: the same from the reachable centres that avoid every blocking hazard box (flammable gas,
   or vision other than clear), minus the voxels inside those boxes. Space behind a passage narrower
   than twice the flight clearance is not reachable at all, so it is not feasible either.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np
import open3d as o3d
from scipy import ndimage

from explorer.errors import UserError
from explorer.log import get_logger
from explorer.scene.limits import DEFAULT_LIMITS, truth_voxels
from explorer.scene.model import Hazard, Scene
from explorer.scene.network import point_in_network
from explorer.sim import truth_cache

log = get_logger(__name__)

CLEAR, NEAR, WALL, OUTSIDE = 1, 2, 3, 4  # OUTSIDE: a voxel whose centre lies beyond the bounds
TOP_LEVEL = 3  # coarse cells of 2**3 voxels per side
_SIX = ndimage.generate_binary_structure(3, 1)
_CUBE = ndimage.generate_binary_structure(3, 3)
_CACHE: dict[str, GroundTruth] = {}
_CACHE_SIZE = 8
SAFETY_MARGIN_M = 0.1  # the planner's default (ValidityChecker.safety_margin_m)


def flight_clearance_m(radius_m: float, map_resolution_m: float, safety_margin_m: float = SAFETY_MARGIN_M) -> float:
    """Least distance (metres) from a wall at which the drone's planner lets its centre be: the robot's
    radius, the planner's safety margin and half a map voxel of discretisation allowance, as
    `ValidityChecker.required_clearance_m` sums them (less its float16 epsilon)."""
    return float(radius_m) + float(safety_margin_m) + 0.5 * float(map_resolution_m)


@dataclass
class GroundTruth:
    """Voxel grids (nx, ny, nz) bool over the scene bounds; voxel (i, j, k) has its centre at
    `origin + (idx + 0.5) * resolution_m`. Volumes in m^3."""

    origin: np.ndarray
    resolution_m: float
    reachable: np.ndarray  # reachable free space (swept by the flown robot, inside the walls)
    feasible: np.ndarray  # the part of it reachable without entering a blocking hazard
    reachable_centres: np.ndarray  # voxels where the robot's centre can be, reachable from start
    feasible_centres: np.ndarray
    interior: np.ndarray  # free space inside the walls connected to start (through narrow passages too),
    # voxels farther than res/2 from a wall
    hazard: np.ndarray  # voxels inside a blocking hazard box
    reachable_free_volume_m3: float
    feasible_free_volume_m3: float
    interior_volume_m3: float
    clearance_m: float = 0.0  # the flight clearance the centres keep from walls (module docstring)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(self.reachable.shape)

    def _lookup(self, grid: np.ndarray, points: np.ndarray, outside: bool) -> np.ndarray:
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        idx = np.floor((p - self.origin) / self.resolution_m).astype(np.int64)
        ok = np.all((idx >= 0) & (idx < np.array(grid.shape)), axis=1)
        out = np.full(len(p), outside, dtype=bool)
        out[ok] = grid[idx[ok, 0], idx[ok, 1], idx[ok, 2]]
        return out

    def is_feasible_at(self, points: np.ndarray) -> np.ndarray:
        """(n,) bool: which (n, 3) world points lie in the feasible free space (outside bounds: False)."""
        return self._lookup(self.feasible, points, False)

    def is_reachable_at(self, points: np.ndarray) -> np.ndarray:
        """(n,) bool: which (n, 3) world points lie in the reachable free space."""
        return self._lookup(self.reachable, points, False)

    def in_hazard_or_infeasible(self, points: np.ndarray) -> np.ndarray:
        """(n,) bool: points inside a blocking hazard box, or in the mine's free space but outside the
        feasible part (beyond a hazard or a too-narrow passage). Rock and outside the bounds: False."""
        in_hazard = self._lookup(self.hazard, points, False)
        infeasible = self._lookup(self.interior & ~self.feasible, points, False)
        return in_hazard | infeasible


_FIELDS = tuple(f.name for f in fields(GroundTruth))


def blocks_robot(hazard: Hazard) -> bool:
    """A hazard the robot must not enter: flammable gas, or any vision other than clear."""
    return hazard.gas == "flammable" or (hazard.vision is not None and hazard.vision != "clear")


def _grid_shape(scene: Scene, res: float) -> np.ndarray:
    return np.maximum(np.ceil((scene.bounds_max - scene.bounds_min) / res - 1e-9).astype(np.int64), 1)


@dataclass
class WallDistances:
    """Exact wall distances of the WALL voxels: `linear` sorted flat indices (k,), `dist_m` (k,) float32."""

    linear: np.ndarray
    dist_m: np.ndarray
    default_m: float = 0.1

    def at(self, idx: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        """(k,) distances of the voxels `idx` (k, 3); half a voxel where none was recorded."""
        lin = np.ravel_multi_index(tuple(idx.T), shape)
        if not len(self.linear):
            return np.full(len(lin), self.default_m, np.float32)
        pos = np.clip(np.searchsorted(self.linear, lin), 0, len(self.linear) - 1)
        return np.where(self.linear[pos] == lin, self.dist_m[pos], self.default_m)


def classify_voxels(rc: o3d.t.geometry.RaycastingScene, origin: np.ndarray, shape: np.ndarray, res: float,
                    radius: float, region: Callable[[np.ndarray, float], np.ndarray] | None = None
                    ) -> tuple[np.ndarray, WallDistances]:
    """(nx, ny, nz) int8 CLEAR / NEAR / WALL by distance to the mesh, refined coarse-to-fine, and the
    exact distances of the WALL voxels (WALL: within `wall_m` = res/2 plus float slack).

    `region(points (n, 3), margin_m) -> (n,) bool`, when given, says which top-level cells can hold
    free space (a procedural network's boxes grown by the margin); the others are OUTSIDE unqueried."""
    wall_m = res / 2 * 1.02 + 1e-4
    top = 2**TOP_LEVEL
    n_top = -(-shape // top)
    padded = n_top * top
    fine = np.zeros(tuple(padded), dtype=np.int8)
    active = np.stack(np.meshgrid(*[np.arange(k) for k in n_top], indexing="ij"), axis=-1).reshape(-1, 3)
    offsets = np.stack(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij"), axis=-1).reshape(-1, 3)
    n_queries = 0
    if region is not None:
        centres = origin + (active + 0.5) * top * res
        keep = region(centres, np.sqrt(3.0) / 2.0 * top * res + 2 * res)
        out_grid = np.zeros(tuple(n_top), dtype=np.int8)
        out_grid[tuple(active[~keep].T)] = OUTSIDE
        fine = np.kron(out_grid, np.ones((top, top, top), dtype=np.int8))
        active = active[keep]
    for level in range(TOP_LEVEL, -1, -1):
        size = 2**level
        centres = origin + (active + 0.5) * size * res
        dist = rc.compute_distance(_tensor(centres, np.float32)).numpy()
        n_queries += len(active)
        hd = np.sqrt(3.0) / 2.0 * (size - 1) * res
        cls = np.zeros(len(active), dtype=np.int8)
        cls[dist - hd >= radius] = CLEAR
        cls[(dist - hd > wall_m) & (dist + hd < radius)] = NEAR
        cls[dist + hd <= wall_m] = WALL
        decided = np.flatnonzero(cls)
        if level > 0:
            level_grid = np.zeros(tuple(padded // size), dtype=np.int8)
            level_grid[tuple(active[decided].T)] = cls[decided]
            block = np.ones((size, size, size), dtype=np.int8)
            up = np.kron(level_grid, block) if decided.size else None
            if up is not None:
                fine = np.where(up > 0, up, fine)
            split = active[cls == 0]
            children = (split[:, None, :] * 2 + offsets[None]).reshape(-1, 3)
            active = children[np.all(children * (size // 2) < shape, axis=1)]
        else:
            fine[tuple(active.T)] = cls
            walls = cls == WALL
            wall_idx, wall_dist = active[walls], dist[walls]
        if len(active) == 0:
            wall_idx, wall_dist = np.zeros((0, 3), np.int64), np.zeros(0, np.float32)
            break
    log.debug("ground truth: %d distance queries for %d voxels", n_queries, int(np.prod(shape)))
    keep = np.all(wall_idx < shape, axis=1)
    lin = np.ravel_multi_index(tuple(wall_idx[keep].T), tuple(shape))
    order = np.argsort(lin)
    distances = WallDistances(lin[order], wall_dist[keep][order], default_m=res / 2)
    return fine[: shape[0], : shape[1], : shape[2]], distances


def _tensor(array: np.ndarray, dtype: type) -> o3d.core.Tensor:
    return o3d.core.Tensor.from_numpy(np.ascontiguousarray(array, dtype=dtype))


def _component_at(mask: np.ndarray, seed: tuple[int, int, int]) -> np.ndarray:
    if not mask[seed]:
        return np.zeros_like(mask)
    labels, _ = ndimage.label(mask, structure=_SIX)
    return labels == labels[seed]


def _seed_voxel(classes: np.ndarray, start_idx: np.ndarray) -> tuple[int, int, int]:
    """The start's voxel, or the nearest CLEAR voxel within one voxel of it (the grid quantises)."""
    i, j, k = (int(v) for v in np.clip(start_idx, 0, np.array(classes.shape) - 1))
    if classes[i, j, k] == CLEAR:
        return i, j, k
    for off in np.stack(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing="ij"), -1).reshape(-1, 3):
        a, b, c = (int(v) for v in np.clip(np.array([i, j, k]) + off, 0, np.array(classes.shape) - 1))
        if classes[a, b, c] == CLEAR:
            return a, b, c
    return i, j, k


def _dilate(mask: np.ndarray, reach_voxels: float) -> np.ndarray:
    """`mask` grown by at least `reach_voxels` in every direction (alternating 6- and 26-neighbour steps,
    a cheap superset of the ball that does not overshoot it by more than about a voxel)."""
    steps = int(np.ceil(reach_voxels))
    out = mask
    for i in range(steps):
        out = ndimage.binary_dilation(out, _SIX if i % 2 == 0 else _CUBE)
    return out


def swept_free_space(centres: np.ndarray, classes: np.ndarray, walls: WallDistances, interior: np.ndarray,
                     origin: np.ndarray, res: float, reach_m: float, rc: o3d.t.geometry.RaycastingScene,
                     exclude: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Voxels within `reach_m` of a robot-centre voxel in `centres` that lie inside the walls (minus
    `exclude`), and their volume in m^3: a wall voxel counts the part of it on the free side,
    0.5 +- distance / res, as for a plane wall."""
    out = np.zeros_like(centres)
    if not centres.any():
        return out, 0.0
    margin = int(np.ceil(reach_m / res)) + 2
    nz = np.argwhere(centres)
    lo = np.maximum(nz.min(axis=0) - margin, 0)
    hi = np.minimum(nz.max(axis=0) + margin + 1, np.array(centres.shape))
    crop = tuple(slice(a, b) for a, b in zip(lo, hi, strict=True))
    near = _dilate(centres[crop], reach_m / res)
    inside = near & interior[crop]
    if exclude is not None:
        inside &= ~exclude[crop]
    cand = np.argwhere(near & (classes[crop] == WALL))
    accepted = np.zeros(len(cand), dtype=bool)
    touching = np.zeros(len(cand), dtype=bool)
    for _ in range(3):  # three rounds: faces, then edges, then corners of the free space
        newly = np.zeros(len(cand), dtype=bool)
        for axis in range(3):
            for sign in (-1, 1):
                step = np.zeros(3, dtype=np.int64)
                step[axis] = sign
                nb = cand - step
                ok = np.all((nb >= 0) & (nb < np.array(inside.shape)), axis=1) & ~accepted & ~newly
                ok[ok] = inside[tuple(nb[ok].T)]
                touching |= ok
                if not ok.any():
                    continue
                ray_origin = origin + (nb[ok] + lo + 0.5) * res
                rays = np.hstack([ray_origin, np.broadcast_to(step.astype(np.float64), ray_origin.shape)])
                t_hit = rc.cast_rays(_tensor(rays, np.float32))["t_hit"].numpy()
                newly[np.flatnonzero(ok)[t_hit > res * (1 - 1e-4)]] = True
        if not newly.any():
            break
        accepted |= newly
        inside[tuple(cand[newly].T)] = True
    touching |= accepted
    cand, accepted = cand[touching], accepted[touching]
    wall_dist = walls.at(cand + lo, classes.shape) / res
    fractions = np.where(accepted, 0.5 + wall_dist, 0.5 - wall_dist).clip(0.0, 1.0)
    if exclude is not None:
        fractions[exclude[crop][tuple(cand.T)]] = 0.0
    out[crop] = inside
    volume = (float(inside.sum()) - float(accepted.sum()) + float(fractions.sum())) * res**3
    return out, volume


def hazard_mask(scene: Scene, origin: np.ndarray, shape: np.ndarray, res: float) -> np.ndarray:
    """(nx, ny, nz) bool: voxel centres inside a blocking hazard box."""
    mask = np.zeros(tuple(shape), dtype=bool)
    for hz in scene.hazards:
        if not blocks_robot(hz):
            continue
        lo = np.clip(np.ceil((hz.box.min - origin) / res - 0.5).astype(np.int64), 0, shape)
        hi = np.clip(np.floor((hz.box.max - origin) / res - 0.5).astype(np.int64) + 1, 0, shape)
        if np.all(hi > lo):
            mask[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = True
    return mask


def scene_key(scene: Scene, res: float, clearance_m: float | None = None) -> str:
    """Hash of what the ground truth depends on: the scene's content, the resolution and the clearance
    (default `flight_clearance_m(radius, res)`)."""
    clearance = flight_clearance_m(scene.robot.radius_m, res) if clearance_m is None else float(clearance_m)
    h = hashlib.blake2b(digest_size=16)
    for arr in (scene.vertices, scene.faces, scene.start, scene.bounds_min, scene.bounds_max):
        h.update(np.ascontiguousarray(arr).tobytes())
    hazards = [(hz.box.min.tolist(), hz.box.max.tolist(), hz.gas, hz.vision) for hz in scene.hazards]
    h.update(repr(hazards).encode())
    h.update(repr((scene.robot.radius_m, res, scene.network, round(clearance, 9))).encode())
    return h.hexdigest()


def compute_ground_truth(scene: Scene, resolution_m: float = 0.2, disk_cache: bool = True,
                         clearance_m: float | None = None) -> GroundTruth:
    """The reachable and feasible free space of `scene`, cached per scene content, resolution and
    clearance in memory and (`disk_cache`) on disk across processes (`explorer.sim.truth_cache`). A grid
    of more voxels than the scene limit `max_truth_voxels` is refused (UserError naming the resolution):
    the loader checked the scene at the map's resolution, a finer one may still be too much.

    clearance_m: how far from walls a robot centre must stay to count (metres); default
    `flight_clearance_m(radius, resolution_m)`, the planner's clearance on a map of that resolution.
    The bare radius gives what the sphere alone could reach (the figure before flight clearance)."""
    usable = resolution_m > 0 and resolution_m != float("inf")
    voxels = truth_voxels(scene.bounds_min, scene.bounds_max, resolution_m) if usable else float("inf")
    if voxels > DEFAULT_LIMITS.max_truth_voxels:
        raise UserError(f"resolution_m: {resolution_m:g} m voxels over the bounds of {scene.name} make "
                        f"{voxels:.3g} voxels, more than the limit of {DEFAULT_LIMITS.max_truth_voxels} "
                        "(max_truth_voxels)")
    clearance = flight_clearance_m(scene.robot.radius_m, resolution_m) if clearance_m is None else float(clearance_m)
    key = scene_key(scene, resolution_m, clearance)
    if key in _CACHE:
        return _CACHE[key]
    cached = truth_cache.load(key) if disk_cache else None
    if cached is not None:
        gt = GroundTruth(**cached, clearance_m=clearance)
    else:
        gt = _compute(scene, resolution_m, clearance)
        if disk_cache:
            truth_cache.store(key, {name: getattr(gt, name) for name in _FIELDS if name != "clearance_m"})
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = gt
    return gt


def _compute(scene: Scene, resolution_m: float, clearance_m: float) -> GroundTruth:
    """The ground truth from the mesh, steps 1-4 of the module docstring (uncached)."""
    res, clearance = float(resolution_m), float(clearance_m)
    origin = np.asarray(scene.bounds_min, dtype=np.float64)
    shape = _grid_shape(scene, res)
    rc = o3d.t.geometry.RaycastingScene()
    rc.add_triangles(_tensor(scene.vertices, np.float32), _tensor(scene.faces, np.uint32))
    region = None
    if scene.network is not None:
        spec, bounds = scene.network, (scene.bounds_min, scene.bounds_max)

        def region(points: np.ndarray, margin_m: float) -> np.ndarray:
            return point_in_network(spec, points, bounds, margin_m=-(margin_m + spec.roughness_m))

    classes, walls = classify_voxels(rc, origin, shape, res, clearance, region)
    for axis in range(3):  # the last voxel layer may poke out of the bounds: counted, never flooded through
        beyond = origin[axis] + (np.arange(shape[axis]) + 0.5) * res > scene.bounds_max[axis] + 1e-6
        index = [slice(None)] * 3
        index[axis] = beyond
        layer = classes[tuple(index)]
        layer[layer != OUTSIDE] = WALL
        classes[tuple(index)] = layer
    seed = _seed_voxel(classes, np.floor((scene.start - origin) / res).astype(np.int64))
    clear = classes == CLEAR
    interior = _component_at(clear | (classes == NEAR), seed)
    hazard = hazard_mask(scene, origin, shape, res)
    reach_m = clearance + 2 * res
    centres = _component_at(clear, seed)
    feasible_centres = _component_at(clear & ~hazard, seed)
    reachable, reachable_m3 = swept_free_space(centres, classes, walls, interior, origin, res, reach_m, rc)
    feasible, feasible_m3 = swept_free_space(feasible_centres, classes, walls, interior, origin, res, reach_m,
                                             rc, exclude=hazard)
    _, interior_m3 = swept_free_space(interior, classes, walls, interior, origin, res, res, rc)
    return GroundTruth(
        origin=origin, resolution_m=res, reachable=reachable, feasible=feasible, reachable_centres=centres,
        feasible_centres=feasible_centres, interior=interior, hazard=hazard,
        reachable_free_volume_m3=reachable_m3,
        feasible_free_volume_m3=feasible_m3,
        interior_volume_m3=interior_m3, clearance_m=clearance,
    )
