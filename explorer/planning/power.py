"""CheckPower (Algorithm 1, line 9): fly a path only when the battery covers it and the way home.

The way home is estimated from the map (the geodesic distance through known free space from the
path's end to home, `geodesic.py`); the drone cannot know a shorter way it has not seen. Battery is
remaining endurance in seconds, drained by flight and hover alike, so the need is expressed in
seconds: flight time of the path and of the way home, plus a hover/think allowance, plus a reserve:
fixed seconds, a share of the remaining battery, and a share of the way home. The last is aviation's
contingency fuel: a way home is flown through a map that still changes (a wall seen anew from another
side, a clearance now a voxel short), and each such conflict costs a re-plan and a detour, so the way
home takes longer than its estimate by an amount that grows with its length (up to 1.27x was measured).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PowerEstimate:
    """The arithmetic of one power check, in seconds (kept for logs and the console)."""

    available_s: float
    path_s: float
    home_s: float
    allowance_s: float
    reserve_s: float

    @property
    def required_s(self) -> float:
        return self.path_s + self.home_s + self.allowance_s + self.reserve_s

    @property
    def ok(self) -> bool:
        return math.isfinite(self.required_s) and self.required_s <= self.available_s

    @property
    def margin_s(self) -> float:
        """Seconds left over after the path, the way home and the reserve (negative: refused)."""
        return self.available_s - self.required_s


def estimate_power(battery_remaining_s: float, path_length_m: float, home_cost_m: float, speed_mps: float,
                   reserve_s: float = 0.0, reserve_fraction: float = 0.0,
                   allowance_s: float = 0.0, home_reserve_fraction: float = 0.0) -> PowerEstimate:
    """The power budget of flying `path_length_m` then `home_cost_m` (metres) at `speed_mps`.

    reserve_fraction: part of `battery_remaining_s` kept back in addition to `reserve_s`.
    allowance_s: hover/think time expected on the way (decisions, re-plans).
    home_reserve_fraction: part of the way home's flight time kept back in addition (contingency).
    An infinite `home_cost_m` (no known way home) makes the estimate refuse.
    """
    if speed_mps <= 0:
        raise ValueError(f"speed must be > 0, got {speed_mps}")
    home_s = float(home_cost_m) / speed_mps
    reserve = float(reserve_s) + float(reserve_fraction) * max(float(battery_remaining_s), 0.0)
    if home_reserve_fraction > 0:  # (0 * inf would be nan: an unknown way home refuses by home_s alone)
        reserve += float(home_reserve_fraction) * home_s
    return PowerEstimate(available_s=float(battery_remaining_s), path_s=float(path_length_m) / speed_mps,
                         home_s=home_s, allowance_s=float(allowance_s), reserve_s=reserve)


def check_power(battery_remaining_s: float, path_length_m: float, home_cost_m: float, speed_mps: float,
                reserve_s: float = 0.0, reserve_fraction: float = 0.0, allowance_s: float = 0.0,
                home_reserve_fraction: float = 0.0) -> bool:
    """CheckPower: True when the battery covers the path, the way home, the allowance and the reserve."""
    return estimate_power(battery_remaining_s, path_length_m, home_cost_m, speed_mps, reserve_s,
                          reserve_fraction, allowance_s, home_reserve_fraction).ok
