"""Ground truth kept on disk between processes, so a mission does not pay the scene's ground truth
(about a second for `mine`) every time it starts in a fresh process (benchmarks run each mission in
its own process, since OMPL's random generator is process-wide).

Why it is safe: the file name is a hash of everything the result depends on, the scene's content and
parameters (`key`, from the caller), the code that computes it (the source of `ground_truth.py` and of
the network geometry it prunes with), the versions of open3d, numpy and scipy, and this module's format
number. A file that is missing, unreadable, truncated or written under another key is ignored and the
ground truth is recomputed and written again (atomically: a temporary file renamed into place). A
cache that cannot be written (read-only home) costs nothing but the recomputation.

Where: `ground-truth/` in the caches' shared folder (`explorer.common.disk_cache`: the console's data
dir, else `$EXPLORER_CACHE_DIR`, else `~/.cache/mine-explorer`), whose size cap evicts the least
recently used files of every cache; a hit counts as a use.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import open3d as o3d
import scipy

from explorer.common import disk_cache
from explorer.log import get_logger

log = get_logger(__name__)

FORMAT_VERSION = 1
MAX_FILES = 32  # ground-truth files kept (see prune)
_GRIDS = ("reachable", "feasible", "reachable_centres", "feasible_centres", "interior", "hazard")
_VOLUMES = ("reachable_free_volume_m3", "feasible_free_volume_m3", "interior_volume_m3")
_SOURCES = (Path(__file__).with_name("ground_truth.py"),
            Path(__file__).resolve().parents[1] / "scene" / "network.py")


def cache_dir() -> Path:
    """The folder of the ground-truth files (not created here)."""
    return disk_cache.cache_root() / "ground-truth"


def code_version() -> str:
    """Hash of the code the ground truth depends on: a change to it invalidates every cached file."""
    header = f"format {FORMAT_VERSION} open3d {o3d.__version__} numpy {np.__version__} scipy {scipy.__version__}"
    return disk_cache.code_hash(header, list(_SOURCES))


def cache_path(key: str) -> Path:
    """The file for a scene key (the caller's hash of the scene and resolution) under this code."""
    return cache_dir() / disk_cache.entry_name("truth", key, code_version(), ".npz")


def load(key: str) -> dict | None:
    """The fields of a cached GroundTruth (grids as (nx, ny, nz) bool, origin (3,) float64, resolution
    and volumes as floats), or None when there is no valid file for `key`."""
    path = cache_path(key)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            if str(data["key"]) != key or int(data["format"]) != FORMAT_VERSION:
                log.warning("ignoring ground-truth cache %s: written for another scene", path)
                return None
            shape = tuple(int(n) for n in data["shape"])
            count = int(np.prod(shape))
            fields: dict = {name: np.unpackbits(data[name], count=count).astype(bool).reshape(shape)
                            for name in _GRIDS}
            fields["origin"] = np.asarray(data["origin"], dtype=np.float64).reshape(3)
            fields["resolution_m"] = float(data["resolution_m"])
            fields.update({name: float(data[name]) for name in _VOLUMES})
        disk_cache.touch(path)
        return fields
    except Exception as exc:  # a damaged or truncated file of any kind: recompute
        log.warning("ignoring unreadable ground-truth cache %s: %s", path, exc)
        return None


def store(key: str, fields: dict) -> None:
    """Write a GroundTruth's fields (as `load` returns them) for `key`; failures are only logged."""
    path = cache_path(key)
    shape = np.asarray(fields["reachable"].shape, dtype=np.int64)
    arrays: dict[str, np.ndarray] = {name: np.packbits(np.asarray(fields[name], dtype=bool).ravel())
                                     for name in _GRIDS}
    arrays.update({name: np.asarray(fields[name], dtype=np.float64) for name in _VOLUMES})

    def write(tmp: Path) -> None:
        np.savez(tmp, key=np.str_(key), format=np.int64(FORMAT_VERSION), shape=shape,
                 origin=np.asarray(fields["origin"], dtype=np.float64),
                 resolution_m=np.float64(fields["resolution_m"]), allow_pickle=False, **arrays)

    if disk_cache.write_atomically(path, write, tmp_suffix=".tmp.npz"):
        prune(path.parent)
        disk_cache.evict()


def prune(folder: Path, keep: int = MAX_FILES) -> int:
    """Delete all but the `keep` most recently written ground-truth files in `folder` (every code
    change and scene edit leaves a file of up to a few MB behind); returns how many were deleted."""
    return disk_cache.keep_newest(folder, "truth-*.npz", keep)
