"""PLY export / import of a `VoxelMap`: occupied (and optionally free) voxel centres, with the state and
log-odds of each, and the map's resolution, bounds and sensor model in header comments, so that
`load_ply` rebuilds an equal map (same states and log-odds for the exported voxels)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from explorer.errors import UserError
from explorer.mapping.blocks import BLOCK_MASK, BLOCK_SHIFT
from explorer.mapping.states import FREE, OCCUPIED

if TYPE_CHECKING:
    from explorer.mapping.voxel_map import MapUpdate, VoxelMap

_VERTEX = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("state", "u1"), ("logodds", "<f4")])
_PARAM_KEYS = ("resolution_m", "prob_hit", "prob_miss", "clamp_min", "clamp_max", "clearance_cap_m")


def export_ply(vmap: VoxelMap, path: Path, include_free: bool = True) -> None:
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


def load_ply(cls: type[VoxelMap], path: Path) -> VoxelMap:
    """Read a PLY written by `export_ply` back into a new map."""
    from explorer.mapping.voxel_map import OccupancyParams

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
    set_voxels(vmap, idx[inside], data["logodds"][inside])
    return vmap


def set_voxels(vmap: VoxelMap, idx: np.ndarray, values_logodds: np.ndarray) -> MapUpdate:
    """Set log-odds (and so states) of (n, 3) in-bounds indices directly, then refresh clearance."""
    from explorer.mapping.voxel_map import MapUpdate

    idx = np.asarray(idx, dtype=np.int64).reshape(-1, 3)
    vals = np.asarray(values_logodds, dtype=np.float32).reshape(-1)
    if len(idx) == 0:
        return vmap._empty_update()
    blocks = np.unique(idx >> BLOCK_SHIFT, axis=0)
    new = blocks[vmap._btab[blocks[:, 0], blocks[:, 1], blocks[:, 2]] < 0]
    vmap._grow(len(new))
    start = int(vmap._nalloc[0])
    rows = np.arange(start, start + len(new), dtype=np.int32)
    vmap._btab[new[:, 0], new[:, 1], new[:, 2]] = rows
    vmap._block_coords[rows] = new
    vmap._nalloc[0] = start + len(new)
    b = vmap._btab[idx[:, 0] >> BLOCK_SHIFT, idx[:, 1] >> BLOCK_SHIFT, idx[:, 2] >> BLOCK_SHIFT]
    m = BLOCK_MASK
    loc = ((idx[:, 0] & m) << (2 * BLOCK_SHIFT)) | ((idx[:, 1] & m) << BLOCK_SHIFT) | (idx[:, 2] & m)
    old = vmap._state[b, loc].copy()
    vals = np.clip(vals, vmap._l_min, vmap._l_max)
    state = np.where(vals >= 0, OCCUPIED, FREE).astype(np.int8)
    vmap._logodds[b, loc] = vals
    vmap._state[b, loc] = state
    vmap._n_free += int(np.sum(state == FREE) - np.sum(old == FREE))
    vmap._n_occ += int(np.sum(state == OCCUPIED) - np.sum(old == OCCUPIED))
    changed = old != state
    if not changed.any():
        return vmap._empty_update()
    lo, hi = idx[changed].min(axis=0), idx[changed].max(axis=0)
    vmap._known_lo = np.minimum(vmap._known_lo, lo)
    vmap._known_hi = np.maximum(vmap._known_hi, hi)
    vmap.clearance.update(lo, hi)
    return MapUpdate(lo, hi, int(changed.sum()), int(np.sum(changed & (state == FREE))),
                     int(np.sum(changed & (state == OCCUPIED))))
