"""What the drone has sensed of hazards, and where: the basis of its no-fly zones.

Every hazard observation of a scan (fog, dust, smoke or dirt seen by the ToF camera; flammable gas read
by the gas sensor) is kept as cells of `cell_m` at the points where rays met the hazard. Nothing here
reads the scene's hazard boxes: the drone only knows what its sensors reported.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from explorer.common.scan import HazardObservation


@dataclass
class HazardMemory:
    """Sensed hazard cells. `margin_m` is the distance the drone keeps from any of them."""

    cell_m: float = 0.4
    margin_m: float = 1.0
    _cells: dict[tuple[int, int, int], tuple[str, str]] = field(default_factory=dict)
    _tree: cKDTree | None = None
    _points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    _labels: list[tuple[str, str]] = field(default_factory=list)
    _dirty: bool = False

    def add(self, observations: tuple[HazardObservation, ...] | list[HazardObservation]) -> int:
        """Remember the observations; returns how many new cells they added."""
        added = 0
        for obs in observations:
            if obs.kind == "vision" and obs.value == "clear":
                continue
            pts = obs.points if len(obs.points) else np.asarray(obs.position, float).reshape(1, 3)
            keys = np.floor(np.asarray(pts, float) / self.cell_m).astype(np.int64)
            for key in map(tuple, np.unique(keys, axis=0)):
                if key not in self._cells:
                    self._cells[key] = (obs.kind, obs.value)
                    added += 1
        if added:
            self._dirty = True
        return added

    def _index(self) -> cKDTree | None:
        if self._dirty:
            keys = np.array(list(self._cells.keys()), dtype=float)
            self._points = (keys + 0.5) * self.cell_m
            self._labels = list(self._cells.values())
            self._tree = cKDTree(self._points)
            self._dirty = False
        return self._tree

    @property
    def empty(self) -> bool:
        return not self._cells

    @property
    def cell_count(self) -> int:
        return len(self._cells)

    def cells(self) -> tuple[np.ndarray, list[tuple[str, str]]]:
        """((k, 3) cell centres, [(kind, value)]), for display."""
        self._index()
        return self._points.copy(), list(self._labels)

    def too_close(self, points: np.ndarray, margin_m: float | None = None) -> np.ndarray:
        """(n,) bool: which points lie within the margin of a sensed hazard cell."""
        pts = np.atleast_2d(np.asarray(points, float))
        tree = self._index()
        if tree is None:
            return np.zeros(len(pts), bool)
        margin = self.margin_m if margin_m is None else margin_m
        dist, _ = tree.query(pts, k=1, distance_upper_bound=margin + self.cell_m)
        return dist <= margin + 0.5 * self.cell_m

    def point_too_close(self, x: float, y: float, z: float) -> bool:
        """One-point form of `too_close`, for the planner's validity callback."""
        tree = self._index()
        if tree is None:
            return False
        dist, _ = tree.query((x, y, z), k=1, distance_upper_bound=self.margin_m + self.cell_m)
        return bool(dist <= self.margin_m + 0.5 * self.cell_m)

    def values_near(self, points: np.ndarray, radius_m: float) -> dict[str, str]:
        """The hazard values sensed within `radius_m` of any of the points: {"vision": v, "gas": g}."""
        tree = self._index()
        out: dict[str, str] = {}
        if tree is None or len(points) == 0:
            return out
        hits = tree.query_ball_point(np.atleast_2d(points), r=radius_m)
        for idx_list in hits:
            for i in idx_list:
                kind, value = self._labels[i]
                out.setdefault(kind, value)
        return out
