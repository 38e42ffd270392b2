"""The plain records of the voxel map that other modules take and give: its parameters
(`OccupancyParams`), what one insertion changed (`MapUpdate`), and how the consumers that defer work
over several updates merge their boxes (`add_merged_box`: the frontier tracker, the validity checker).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class OccupancyParams:
    """Map parameters: resolution (metres), OctoMap's sensor model, and the clearance cap (metres)."""

    resolution_m: float = 0.2
    prob_hit: float = 0.7
    prob_miss: float = 0.4
    clamp_min: float = 0.12
    clamp_max: float = 0.97
    clearance_cap_m: float = 2.0


@dataclass(frozen=True)
class MapUpdate:
    """What one insertion changed. `lo`, `hi`: (3,) int64 inclusive index box of the voxels whose state
    changed (lo > hi when nothing did); `changed_voxels`: how many changed state; `newly_free`,
    `newly_occupied`: how many of them became free / occupied."""

    lo: np.ndarray
    hi: np.ndarray
    changed_voxels: int
    newly_free: int
    newly_occupied: int
    rays: int = 0

    @property
    def empty(self) -> bool:
        return self.changed_voxels == 0


def add_merged_box(boxes: list[tuple[np.ndarray, np.ndarray]], lo: np.ndarray, hi: np.ndarray) -> None:
    """Append the inclusive index box lo..hi to `boxes`, merging it with any box whose union costs no
    more voxels than the two apart. Consecutive scans change almost the same box, so work deferred over
    a flight then touches each voxel about once instead of once per scan."""
    merged = True
    while merged:
        merged = False
        vol = float(np.prod(hi - lo + 1))
        for k, (plo, phi) in enumerate(boxes):
            ulo, uhi = np.minimum(lo, plo), np.maximum(hi, phi)
            if float(np.prod(uhi - ulo + 1)) <= vol + float(np.prod(phi - plo + 1)):
                del boxes[k]
                lo, hi, merged = ulo, uhi, True
                break
    boxes.append((lo, hi))
