"""The operator's no-go boxes: parts of the space the drone must not fly into, drawn or typed in the
console while it flies. They are no-fly zones for the planner, exactly like a sensed hazard, and the
regions they touch are avoided by the rules (`avoid(R, operator)`). Boxes are only ever added."""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NoGoBox:
    """An axis-aligned box, `min` and `max` (3,) metres in the world frame, named for the operator."""

    name: str
    min: np.ndarray
    max: np.ndarray

    def touches(self, lo: np.ndarray, hi: np.ndarray) -> bool:
        """Whether the box overlaps the box [lo, hi] (a region's bounding box)."""
        return bool(np.all(self.min <= np.asarray(hi)) and np.all(np.asarray(lo) <= self.max))


class NoGoZones:
    """The boxes, with the margin (metres) a state keeps from them: the drone's radius, so that no part
    of it enters a box. Reads from the planner's threads, adds from the mission's."""

    def __init__(self, margin_m: float = 0.0) -> None:
        self.margin_m = float(margin_m)
        self._boxes: list[NoGoBox] = []
        self._lo = np.zeros((0, 3))
        self._hi = np.zeros((0, 3))
        self._lock = threading.Lock()

    @property
    def empty(self) -> bool:
        return not self._boxes

    @property
    def count(self) -> int:
        return len(self._boxes)

    def boxes(self) -> list[NoGoBox]:
        return list(self._boxes)

    def add(self, name: str, lo: np.ndarray, hi: np.ndarray) -> NoGoBox:
        """Add the box [lo, hi] (corners in any order); returns it."""
        a, b = np.asarray(lo, float).reshape(3), np.asarray(hi, float).reshape(3)
        box = NoGoBox(name, np.minimum(a, b), np.maximum(a, b))
        with self._lock:
            self._boxes.append(box)
            self._lo = np.vstack([self._lo, box.min - self.margin_m])
            self._hi = np.vstack([self._hi, box.max + self.margin_m])
        return box

    def too_close(self, points: np.ndarray) -> np.ndarray:
        """(n,) bool: the points (n, 3) within the margin of a box."""
        pts = np.atleast_2d(np.asarray(points, float))
        lo, hi = self._lo, self._hi
        if not len(lo):
            return np.zeros(len(pts), bool)
        inside = (pts[:, None, :] >= lo[None]) & (pts[:, None, :] <= hi[None])
        return np.any(np.all(inside, axis=2), axis=1)

    def touched(self, boxes: dict[str, tuple[np.ndarray, np.ndarray]]) -> list[str]:
        """The ids of `boxes` (id -> (lo, hi), a region's bounding box) that a no-go box overlaps."""
        return sorted(rid for rid, (lo, hi) in boxes.items() if any(b.touches(lo, hi) for b in self._boxes))
