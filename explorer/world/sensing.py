"""Where the drone has sensed from: the places it scanned (a ToF snapshot and a gas reading each), so
that later questions (was this frontier seen close up? has the gas detector come within range of this
region's entrance?) are answered from its own record, not from ground truth."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree


class ScanOrigins:
    """The places the drone scanned from, kept `spacing_m` apart (a hover scans the same place again
    and again), with a k-d tree over them rebuilt only when one was added."""

    def __init__(self, spacing_m: float) -> None:
        self.spacing_m = spacing_m
        self.points: list[np.ndarray] = []
        self._tree: cKDTree | None = None

    def add(self, origin: np.ndarray) -> None:
        """Note a scan at `origin` (3,) metres, unless the last one kept was within `spacing_m`."""
        origin = np.asarray(origin, dtype=np.float64)
        if not self.points or np.linalg.norm(origin - self.points[-1]) >= self.spacing_m:
            self.points.append(origin.copy())
            self._tree = None

    @property
    def tree(self) -> cKDTree | None:
        """The k-d tree of the origins; None before the first scan."""
        if self._tree is None and self.points:
            self._tree = cKDTree(np.asarray(self.points, dtype=np.float64))
        return self._tree


class ClosestApproach:
    """How close the drone's sensors have come to each region: the least distance from any place it
    scanned from to any of the region's anchor points (its entrances, its centroid), metres. A region
    first segmented after the drone flew past it still knows it was sensed."""

    def __init__(self) -> None:
        self.distance_m: dict[str, float] = {}

    def note(self, region_id: str, distance_m: float) -> None:
        if distance_m < self.distance_m.get(region_id, math.inf):
            self.distance_m[region_id] = distance_m

    def of(self, region_id: str) -> float:
        return self.distance_m.get(region_id, math.inf)
