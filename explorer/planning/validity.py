"""Which drone positions are safe: known free with enough clearance from anything not known free.

A state is valid when its voxel is FREE and the map's clearance there (distance to the nearest
occupied-or-unknown voxel) is at least `robot_radius_m + safety_margin_m + discretisation_allowance_m`.
Unknown space therefore repels the drone just like walls do: it is never flown through.

The allowance covers the voxelisation: clearance is measured between voxel centres, while the drone
can be anywhere in its voxel and the wall anywhere in the occupied voxel. Half a voxel (the default)
plus the default margin of half a voxel keeps the drone at least its radius from an axis-aligned wall.

The OMPL callback is the cost of planning (design notes), so planning uses a `ValiditySnapshot`: the
valid/invalid bits of the known part of the map frozen into a `bytes` object, looked up with three
multiplications and one index per state. Execution checks against the live map.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from explorer.mapping import FREE, add_merged_box
from explorer.planning.grid_dijkstra import grid_dijkstra

ROOMY_PENALTY_M = 1.0  # see ValidityChecker.nearest_valid_state(roomy_margin_m=...)


def segment_samples(path: np.ndarray, step_m: float) -> np.ndarray:
    """(k - 1,) int64: how many samples `densify` puts on each segment of the (k, 3) polyline, its
    start vertex included and its end vertex not (the last vertex closes the sequence)."""
    d = np.diff(np.asarray(path, dtype=np.float64).reshape(-1, 3), axis=0)
    return np.maximum(np.ceil(np.linalg.norm(d, axis=1) / step_m).astype(np.int64), 1)


def densify(path: np.ndarray, step_m: float) -> np.ndarray:
    """Samples along a polyline no further apart than `step_m`, vertices included.

    path: (k, 3) float64 metres. Returns (m, 3) float64.
    """
    path = np.asarray(path, dtype=np.float64).reshape(-1, 3)
    if len(path) < 2:
        return path.copy()
    d = path[1:] - path[:-1]
    n = segment_samples(path, step_m)
    seg = np.repeat(np.arange(len(d)), n)  # all segments at once: CheckCollision runs this every scan
    k = np.arange(len(seg)) - np.repeat(np.cumsum(n) - n, n)
    t = k.astype(np.float64)[:, None] / n[seg][:, None]
    return np.concatenate([path[:-1][seg] + t * d[seg], path[-1:]])


def path_length(path: np.ndarray) -> float:
    """Length in metres of a (k, 3) polyline."""
    path = np.asarray(path, dtype=np.float64).reshape(-1, 3)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


@dataclass
class ValiditySnapshot:
    """The valid bits of an index box of the map, frozen at one moment.

    lo: (3,) int64 first voxel index of the box; shape: (3,) its size in voxels;
    corner: (3,) float64 world position of the box's lower corner; resolution_m: voxel edge;
    data: the valid bits as C-ordered bytes (0/1); mask: (nx, ny, nz) bool view of the same memory.
    The checker refreshes a snapshot in place when told of map updates, so read it, don't keep it.
    """

    lo: np.ndarray
    shape: np.ndarray
    corner: np.ndarray
    resolution_m: float
    mask: np.ndarray
    data: bytearray

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """World (min (3,), max (3,)) of the box."""
        return self.corner.copy(), self.corner + self.shape * self.resolution_m

    def is_valid(self, points: np.ndarray) -> np.ndarray:
        """(n,) bool for (n, 3) world points, outside the box = invalid."""
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        idx = np.floor((p - self.corner) / self.resolution_m).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < self.shape), axis=1)
        out = np.zeros(len(p), dtype=bool)
        i = idx[inside]
        out[inside] = self.mask[i[:, 0], i[:, 1], i[:, 2]]
        return out

    def make_callback(self, counter: list[int]) -> Callable[[object], bool]:
        """An OMPL state validity callback over this snapshot; counts calls in counter[0]."""
        ox, oy, oz = (float(v) for v in self.corner)
        inv = 1.0 / self.resolution_m
        nx, ny, nz = (int(v) for v in self.shape)
        data = self.data

        def is_state_valid(state: object) -> bool:
            counter[0] += 1
            x = (state[0] - ox) * inv  # type: ignore[index]
            y = (state[1] - oy) * inv  # type: ignore[index]
            z = (state[2] - oz) * inv  # type: ignore[index]
            if x < 0.0 or y < 0.0 or z < 0.0:
                return False
            i, j, k = int(x), int(y), int(z)
            if i >= nx or j >= ny or k >= nz:
                return False
            return data[(i * ny + j) * nz + k] == 1

        return is_state_valid


class ValidityChecker:
    """Valid states of the drone against the live map (see the module docstring).

    vmap: the occupancy map (explorer.mapping.VoxelMap or anything with its interface).
    """

    def __init__(
        self,
        vmap,
        robot_radius_m: float,
        safety_margin_m: float = 0.1,
        discretisation_allowance_m: float | None = None,
    ) -> None:
        self.vmap = vmap
        self.robot_radius_m = float(robot_radius_m)
        self.safety_margin_m = float(safety_margin_m)
        res = float(vmap.resolution_m)
        allowance = 0.5 * res if discretisation_allowance_m is None else float(discretisation_allowance_m)
        self.discretisation_allowance_m = allowance
        # An epsilon so that a clearance stored as float16 equal to the bound counts as enough.
        self.required_clearance_m = self.robot_radius_m + self.safety_margin_m + allowance - 1e-3
        self.checks = 0
        self.full_rebuilds = 0
        self._snap: ValiditySnapshot | None = None
        self._snap_key: tuple | None = None
        self._snap_token: object = None
        self._dirty: list[tuple[np.ndarray, np.ndarray]] = []

    @property
    def resolution_m(self) -> float:
        return float(self.vmap.resolution_m)

    def is_valid(self, points: np.ndarray) -> np.ndarray:
        """(n,) bool: which of the (n, 3) world points are valid drone positions now."""
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        self.checks += len(p)
        at_least = getattr(self.vmap, "clearance_at_least", None)
        if at_least is not None:  # the same answer without bringing stale clearance up to date
            return np.asarray(at_least(p, self.required_clearance_m), dtype=bool)
        return np.asarray(self.vmap.clearance_at(p), dtype=np.float64) >= self.required_clearance_m

    def plannable(self, points: np.ndarray) -> np.ndarray:
        """(n,) bool: which of the (n, 3) points the planner will take as a start or goal: valid
        themselves and in the planner's snapshot, which judges a point by its voxel's centre. A point
        can be valid while its voxel's centre is not (a drone that stopped at a hazard's margin), and
        then every plan from it failed at once as an invalid start while Navigate saw nothing to
        recover from."""
        p = np.atleast_2d(np.asarray(points, dtype=np.float64))
        return self.is_valid(p) & self.snapshot().is_valid(p)

    def first_invalid(self, path: np.ndarray, step_m: float | None = None) -> int | None:
        """Index into `densify(path, step_m)` of the first invalid sample, None if all are valid.

        step_m defaults to a quarter voxel: finer than the map, so no voxel is stepped over.
        """
        conflict = self.first_conflict(path, step_m)
        return None if conflict is None else conflict[0]

    def first_conflict(self, path: np.ndarray, step_m: float | None = None) -> tuple[int, np.ndarray] | None:
        """`first_invalid` and that sample's (3,) position, from the one densified path."""
        samples = densify(path, step_m or 0.25 * self.resolution_m)
        bad = np.flatnonzero(~self.is_valid(samples))
        return (int(bad[0]), samples[bad[0]]) if len(bad) else None

    def path_is_valid(self, path: np.ndarray, step_m: float | None = None) -> bool:
        """True when every point along the (k, 3) polyline, sampled finer than a voxel, is valid."""
        return self.first_invalid(path, step_m) is None

    def valid_box(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(nx, ny, nz) bool valid voxels of the inclusive index box lo..hi (clipped to the grid).

        The map's clearance is 0 wherever a voxel is not free (the contract), so one array suffices.
        """
        lo, hi = self._clip(lo, hi)
        return self.restrict(lo, hi, np.asarray(self.vmap.dense_clearance(lo, hi)) >= self.required_clearance_m)

    def restrict(self, lo: np.ndarray, hi: np.ndarray, clear: np.ndarray) -> np.ndarray:
        """The valid voxels among `clear` (the voxels of the clipped box lo..hi with enough clearance):
        all of them here; a subclass with extra conditions (no-fly zones) overrides this, and its
        conditions then hold wherever validity is asked (snapshots, `nearest_valid_state`)."""
        return clear

    def note_update(self, update) -> None:
        """Tell the checker what a map insertion changed (a MapUpdate with inclusive `lo`, `hi`
        index boxes), so the next snapshot refreshes only around it. Navigate does this for its own
        scans; whoever else inserts scans should too (unnoticed changes are caught by the map's
        voxel counts, at the price of a full rebuild)."""
        if getattr(update, "changed_voxels", 1) == 0:
            return
        grow = int(np.ceil(self.required_clearance_m / self.resolution_m)) + 1
        lo, hi = np.asarray(update.lo, np.int64) - grow, np.asarray(update.hi, np.int64) + grow
        add_merged_box(self._dirty, lo, hi)

    def cache_token(self) -> object:
        """Something that changes whenever validity changes for a reason other than the map (e.g. new
        no-fly zones). A subclass that adds conditions in `valid_box` should override this (return a
        version number); if it does not, snapshots are rebuilt in full every time, which is safe."""
        if type(self).valid_box is not ValidityChecker.valid_box or type(self).restrict is not ValidityChecker.restrict:
            return object()  # equal to nothing: never reuse a snapshot of unknown extra conditions
        return None

    def _map_key(self) -> tuple:
        lo, hi = self.vmap.known_index_box()
        counts = (getattr(self.vmap, "free_volume_m3", 0.0), getattr(self.vmap, "occupied_volume_m3", 0.0))
        version = getattr(self.vmap, "version", None)
        return (*counts, *np.asarray(lo).tolist(), *np.asarray(hi).tolist(), version)

    def snapshot(self, pad_vox: int = 16) -> ValiditySnapshot:
        """The valid bits of the known part of the map (plus `pad_vox` for growth) for planning.

        Kept between calls and refreshed in place around noted updates; rebuilt in full when the known
        space outgrows it or the map changed in a way nobody noted.
        """
        key, token = self._map_key(), self.cache_token()
        snap = self._snap
        lo, hi = self.vmap.known_index_box()
        lo, hi = np.asarray(lo, np.int64), np.asarray(hi, np.int64)
        outgrown = snap is None or np.any(lo < snap.lo) or np.any(hi >= snap.lo + snap.shape)
        if outgrown or token != self._snap_token or (key != self._snap_key and not self._dirty):
            snap = self._build_snapshot(lo - pad_vox, hi + pad_vox)
        else:
            assert snap is not None  # not outgrown, so there is a snapshot
            for dlo, dhi in self._dirty:
                a = np.maximum(dlo, snap.lo)
                b = np.minimum(dhi, snap.lo + snap.shape - 1)
                if np.all(b >= a):
                    la, lb = a - snap.lo, b - snap.lo + 1
                    snap.mask[la[0]:lb[0], la[1]:lb[1], la[2]:lb[2]] = self.valid_box(a, b)
        self._dirty.clear()
        self._snap, self._snap_key, self._snap_token = snap, key, token
        return snap

    def _build_snapshot(self, lo: np.ndarray, hi: np.ndarray) -> ValiditySnapshot:
        self.full_rebuilds += 1
        lo, hi = self._clip(lo, hi)
        valid = self.valid_box(lo, hi)
        data = bytearray(valid.astype(np.uint8).tobytes())
        mask = np.frombuffer(data, dtype=np.uint8).reshape(valid.shape).view(np.bool_)
        corner = np.asarray(self.vmap.origin, dtype=np.float64) + lo * self.resolution_m
        return ValiditySnapshot(lo=lo, shape=np.array(valid.shape, dtype=np.int64), corner=corner,
                                resolution_m=self.resolution_m, mask=mask, data=data)

    def nearest_valid_state(
        self, point: np.ndarray, toward: np.ndarray | None = None, max_radius_m: float = 3.0,
        toward_weight: float = 0.1, accept: Callable[[np.ndarray], np.ndarray] | None = None,
        roomy_margin_m: float = 0.0,
    ) -> np.ndarray | None:
        """The valid voxel centre nearest to `point` reached through known free space, or None.
        Valid as `is_valid` and the planner's snapshot say (with a subclass's extra conditions).

        The search walks outward from `point` over FREE voxels only (so it never crosses a wall into
        another tunnel) up to `max_radius_m`, and picks the valid voxel minimising the walked distance
        plus `toward_weight` times its distance to `toward` (the robot: prefer the robot's side).
        accept: optional filter, (m, 3) candidate positions -> (m,) bool (e.g. "sees the target").
        roomy_margin_m: when > 0, voxels with this much clearance beyond the requirement are preferred
        (the others cost as much as walking ROOMY_PENALTY_M further): a goal right at the clearance
        limit turns invalid with the next noisy wall return as the drone approaches it, and every such
        conflict is a stop and a re-plan.
        point, toward: (3,) metres. Returns (3,) float64 or None when nothing valid is near.
        """
        point = np.asarray(point, dtype=np.float64).reshape(3)
        roomy = roomy_margin_m <= 0 or (float(np.asarray(self.vmap.clearance_at(point[None]))[0])
                                        >= self.required_clearance_m + roomy_margin_m)
        if roomy and self.plannable(point[None])[0] and (accept is None or accept(point[None])[0]):
            return point.copy()
        res = self.resolution_m
        r_vox = int(np.ceil(max_radius_m / res))
        centre_idx, inb = self.vmap.world_to_index(point[None])
        centre_idx = np.asarray(centre_idx)[0]
        lo, hi = self._clip(centre_idx - r_vox, centre_idx + r_vox)
        states = np.asarray(self.vmap.dense_states(lo, hi))
        free = states == FREE
        if not free.any():
            return None
        clearance = np.asarray(self.vmap.dense_clearance(lo, hi))
        # restricted, not the clearance alone: a subclass's extra conditions (the no-fly zones around
        # sensed hazards) hold for the chosen state too, or the planner, which checks them, refuses it
        valid = free & self.restrict(lo, hi, clearance >= self.required_clearance_m)
        if not valid.any():
            return None
        free_idx = np.argwhere(free)
        centres = np.asarray(self.vmap.index_to_world(free_idx + lo), dtype=np.float64)
        offset = np.linalg.norm(centres - point, axis=1)
        if offset.min() > max_radius_m:  # e.g. a point far outside the map: nothing free within reach
            return None
        near = offset <= max(offset.min(), 0.0) + 1.5 * res  # seed where `point` meets free space
        dist = grid_dijkstra(free, free_idx[near], offset[near], res, max_dist_m=2.0 * max_radius_m)
        cand = np.argwhere(valid & np.isfinite(dist))
        if not len(cand):
            return None
        cost = dist[cand[:, 0], cand[:, 1], cand[:, 2]]
        if roomy_margin_m > 0:
            room = clearance[cand[:, 0], cand[:, 1], cand[:, 2]]
            cost = cost + ROOMY_PENALTY_M * (room < self.required_clearance_m + roomy_margin_m)
        cand_world = np.asarray(self.vmap.index_to_world(cand + lo), dtype=np.float64)
        if accept is not None:
            keep = np.asarray(accept(cand_world), dtype=bool)
            if not keep.any():
                return None
            cand_world, cost = cand_world[keep], cost[keep]
        if toward is not None:
            cost = cost + toward_weight * np.linalg.norm(cand_world - np.asarray(toward, float), axis=1)
        return cand_world[int(np.argmin(cost))]

    def _clip(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        shape = np.asarray(self.vmap.shape, dtype=np.int64)
        lo = np.clip(np.asarray(lo, dtype=np.int64), 0, shape - 1)
        hi = np.clip(np.asarray(hi, dtype=np.int64), 0, shape - 1)
        return lo, np.maximum(hi, lo)
