"""What one snapshot of the time-of-flight camera gives the drone. Nothing here is ground truth."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class HazardObservation:
    """A hazard the sensors perceived: `kind` "vision" (fog/dust/smoke/dirt seen by the ToF camera) or
    "gas" (a flammable-gas reading); `value` the perceived value; `position` (3,) float64, metres,
    world frame: where it was perceived (mean entry point of the rays that met it); `rays` how many;
    `points` the individual entry points, so the drone can keep a no-fly zone of what it sensed."""

    kind: str
    value: str
    position: np.ndarray
    rays: int = 1
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.float32))
    """(k, 3) float32: where individual rays entered the hazard (all of them, or a sample)."""


@dataclass(frozen=True)
class Scan:
    """One 360 degree snapshot.

    origin:    (3,) float64, metres, world frame: the sensor position.
    endpoints: (n, 3) float32, metres, world frame: where each kept ray ended (a return, or the
               point at max range when nothing came back). Dropped rays are not in the arrays.
    hit:       (n,) bool: True where the ray returned from a surface (or a spurious return in fog);
               False where it ran to max range (clears space, marks nothing occupied).
    time_s:    simulated time of the snapshot.
    vision:    the worst vision value seen in this scan ("clear" when nothing degraded it).
    gas:       "flammable" when the gas sensor read flammable gas, else "notFlammable".
    observations: the hazards perceived, with where.
    """

    origin: np.ndarray
    endpoints: np.ndarray
    hit: np.ndarray
    time_s: float = 0.0
    vision: str = "clear"
    gas: str = "notFlammable"
    observations: tuple[HazardObservation, ...] = field(default_factory=tuple)

    @property
    def points(self) -> np.ndarray:
        """(k, 3) float32: the returns only (the point cloud)."""
        return self.endpoints[self.hit]

    @property
    def ranges_m(self) -> np.ndarray:
        """(n,) float32: length of every kept ray."""
        return np.linalg.norm(self.endpoints - self.origin.astype(np.float32), axis=1)
