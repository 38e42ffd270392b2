"""The simulated drone's body: where it is, how fast it may fly, how long it has been airborne and how
much battery is left. Pure state and bookkeeping; it carries no sensor (the mission composes a `Drone`
with a `ToFSensor`) and knows nothing about the scene (collision checks are the planner's job).

Battery is remaining endurance in seconds, drained one-for-one by flying and hovering alike (the
paper's time budgets of Problems 2-4 are battery limits).
"""

from __future__ import annotations

import numpy as np

from explorer.log import get_logger
from explorer.scene.model import RobotSpec

log = get_logger(__name__)


def _point(value: np.ndarray, what: str) -> np.ndarray:
    p = np.asarray(value, dtype=np.float64).reshape(-1)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f"{what} must be a finite (3,) point, got {value!r}")
    return p


class Drone:
    """A point robot of `spec.radius_m` flying straight segments at up to `spec.max_speed_mps`.

    position:            (3,) float64, metres, world frame.
    home:                (3,) float64, where it must return (default: the start position).
    battery_remaining_s: seconds of endurance left; starts at `spec.endurance_s`, never below 0.
    flight_time_s:       seconds spent moving (segments flown).
    hover_time_s:        seconds spent hovering in place (deciding, scanning).
    airborne_time_s:     flight_time_s + hover_time_s (what the battery paid for).
    path_length_m:       metres flown.
    """

    def __init__(self, position: np.ndarray, spec: RobotSpec | None = None, home: np.ndarray | None = None):
        self.spec = spec if spec is not None else RobotSpec()
        if self.spec.max_speed_mps <= 0 or self.spec.endurance_s < 0:
            raise ValueError(f"robot needs max_speed_mps > 0 and endurance_s >= 0, got {self.spec}")
        self.position = _point(position, "position").copy()
        self.home = self.position.copy() if home is None else _point(home, "home").copy()
        self.battery_remaining_s = float(self.spec.endurance_s)
        self.flight_time_s = 0.0
        self.hover_time_s = 0.0
        self.path_length_m = 0.0

    @property
    def max_speed_mps(self) -> float:
        return float(self.spec.max_speed_mps)

    @property
    def airborne_time_s(self) -> float:
        return self.flight_time_s + self.hover_time_s

    @property
    def battery_empty(self) -> bool:
        return self.battery_remaining_s <= 0.0

    def _drain(self, seconds: float) -> None:
        if seconds > self.battery_remaining_s:
            log.warning("battery exhausted: needed %.2f s, had %.2f s", seconds, self.battery_remaining_s)
        self.battery_remaining_s = max(0.0, self.battery_remaining_s - seconds)

    def travel_time_s(self, distance_m: float, speed_mps: float | None = None) -> float:
        """Seconds to fly `distance_m` at `speed_mps` (default and cap: the spec's max speed)."""
        if distance_m < 0:
            raise ValueError(f"distance must be >= 0, got {distance_m}")
        return float(distance_m) / self._speed(speed_mps)

    def _speed(self, speed_mps: float | None) -> float:
        if speed_mps is None:
            return self.max_speed_mps
        if not 0 < speed_mps <= self.max_speed_mps:
            raise ValueError(f"speed must be in (0, {self.max_speed_mps}] m/s, got {speed_mps}")
        return float(speed_mps)

    def move_to(self, point: np.ndarray, speed_mps: float | None = None) -> float:
        """Fly a straight segment towards `point` (3,); returns its duration in seconds, which is added
        to the flight time and drained from the battery. A battery that runs out on the way ends the
        flight there: the drone comes down at the point its last second of endurance reached
        (`battery_empty` then tells; the mission checks power before it commits, so this is a fault)."""
        target = _point(point, "point")
        distance = float(np.linalg.norm(target - self.position))
        seconds = distance / self._speed(speed_mps)
        if seconds > self.battery_remaining_s:
            log.warning("battery exhausted: needed %.2f s, had %.2f s; the drone comes down", seconds,
                        self.battery_remaining_s)
            fraction = self.battery_remaining_s / seconds
            target = self.position + fraction * (target - self.position)
            distance, seconds = fraction * distance, self.battery_remaining_s
        self.position = target.copy()
        self.path_length_m += distance
        self.flight_time_s += seconds
        self.battery_remaining_s = max(0.0, self.battery_remaining_s - seconds)
        return seconds

    def follow(self, path: np.ndarray, speed_mps: float | None = None) -> float:
        """Fly a polyline (k, 3) point by point (a first point equal to the position costs nothing);
        returns the total seconds."""
        points = np.asarray(path, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"path must be (k, 3), got shape {points.shape}")
        return sum(self.move_to(p, speed_mps) for p in points)

    def hover(self, seconds: float) -> None:
        """Stay in place for `seconds` (thinking, scanning): drains the battery like flight does."""
        if not np.isfinite(seconds) or seconds < 0:
            raise ValueError(f"hover time must be a finite number >= 0, got {seconds}")
        self.hover_time_s += float(seconds)
        self._drain(float(seconds))

    def distance_to_home_m(self) -> float:
        """Straight-line distance (metres) from the position to home."""
        return float(np.linalg.norm(self.position - self.home))

    def at_home(self, tol_m: float = 0.5) -> bool:
        """Whether the drone is within `tol_m` metres of home."""
        if tol_m < 0:
            raise ValueError(f"tolerance must be >= 0, got {tol_m}")
        return self.distance_to_home_m() <= tol_m

    def __repr__(self) -> str:
        x, y, z = self.position
        return (
            f"Drone(at=({x:.2f}, {y:.2f}, {z:.2f}), battery={self.battery_remaining_s:.1f} s, "
            f"flown={self.path_length_m:.1f} m)"
        )
