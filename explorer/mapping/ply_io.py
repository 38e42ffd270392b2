"""PLY export / import of a `VoxelMap`: occupied (and optionally free) voxel centres, with the state and
log-odds of each, and the map's resolution, bounds and sensor model in header comments, so that
`load_ply` rebuilds an equal map (same states and log-odds for the exported voxels).

The file format only: what it reads and writes of a map is `PlyMap` (the `VoxelMap` methods that call
it, `export_ply` / `load_ply`, are the way in)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Protocol, TypeVar

import numpy as np

from explorer.errors import UserError
from explorer.mapping.records import MapUpdate, OccupancyParams

_VERTEX = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("state", "u1"), ("logodds", "<f4")])
_PARAM_KEYS = ("resolution_m", "prob_hit", "prob_miss", "clamp_min", "clamp_max", "clearance_cap_m")


class PlyMap(Protocol):
    """What the PLY codec reads and writes of a map (`VoxelMap` is one): its bounds and parameters, the
    voxels it knows and their states and log-odds, and a direct write of log-odds."""

    params: OccupancyParams
    origin: np.ndarray
    bounds_max: np.ndarray

    def occupied_voxel_indices(self) -> np.ndarray: ...
    def free_voxel_indices(self) -> np.ndarray: ...
    def index_to_world(self, idx) -> np.ndarray: ...
    def world_to_index(self, points) -> tuple[np.ndarray, np.ndarray]: ...
    def states(self, idx) -> np.ndarray: ...
    def logodds_at_index(self, idx) -> np.ndarray: ...
    def set_voxels(self, idx, values_logodds) -> MapUpdate: ...


M = TypeVar("M", bound=PlyMap)


def export_ply(vmap: PlyMap, path: Path, include_free: bool = True) -> None:
    """Write a binary little-endian PLY: one vertex per occupied (and free) voxel centre, metres."""
    parts = [vmap.occupied_voxel_indices()]
    if include_free:
        parts.append(vmap.free_voxel_indices())
    idx = np.concatenate(parts) if parts else np.zeros((0, 3), np.int64)
    xyz = vmap.index_to_world(idx)
    data = np.empty(len(idx), _VERTEX)
    data["x"], data["y"], data["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    data["state"] = vmap.states(idx)
    data["logodds"] = vmap.logodds_at_index(idx)
    p = vmap.params
    header = [
        "ply",
        "format binary_little_endian 1.0",
        "comment mine-explorer voxel map: vertices are voxel centres, state 1 free 2 occupied",
        f"comment bounds_min {' '.join(repr(float(v)) for v in vmap.origin)}",
        f"comment bounds_max {' '.join(repr(float(v)) for v in vmap.bounds_max)}",
        *(f"comment {k} {getattr(p, k)!r}" for k in _PARAM_KEYS),
        f"comment include_free {int(include_free)}",
        f"element vertex {len(idx)}",
        "property float x",
        "property float y",
        "property float z",
        "property uchar state",
        "property float logodds",
        "end_header",
    ]
    with open(path, "wb") as fh:
        fh.write(("\n".join(header) + "\n").encode("ascii"))
        fh.write(data.tobytes())


def load_ply(cls: Callable[[list[float], list[float], OccupancyParams], M], path: Path) -> M:
    """Read a PLY written by `export_ply` back into a new map, made by `cls(bounds_min, bounds_max,
    params)` (the map's class)."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise UserError(f"{path}: cannot read map PLY: {exc.strerror}") from exc
    end = raw.find(b"end_header\n")
    if not raw.startswith(b"ply") or end < 0:
        raise UserError(f"{path}: not a PLY file")
    comments: dict[str, list[str]] = {}
    count = 0
    for line in raw[:end].decode("ascii", "replace").splitlines():
        words = line.split()
        if words[:1] == ["comment"] and len(words) >= 3:
            comments[words[1]] = words[2:]
        elif words[:2] == ["element", "vertex"]:
            count = int(words[2])
    missing = [k for k in ("bounds_min", "bounds_max", "resolution_m") if k not in comments]
    if missing:
        raise UserError(f"{path}: not a voxel map PLY (missing header comment {missing[0]})")
    params = OccupancyParams(**{k: float(comments[k][0]) for k in _PARAM_KEYS if k in comments})
    vmap = cls([float(v) for v in comments["bounds_min"]], [float(v) for v in comments["bounds_max"]], params)
    body = raw[end + len(b"end_header\n") :]
    if len(body) < count * _VERTEX.itemsize:
        raise UserError(f"{path}: truncated PLY ({count} vertices announced)")
    data = np.frombuffer(body, _VERTEX, count)
    xyz = np.stack([data["x"], data["y"], data["z"]], 1).astype(np.float64)
    idx, inside = vmap.world_to_index(xyz)
    vmap.set_voxels(idx[inside], data["logodds"][inside])
    return vmap
