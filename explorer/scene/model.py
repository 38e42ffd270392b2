"""The scene as plain dataclasses: what a `scene.yaml` describes once it is loaded and meshed.

Every array is float64 in metres, world frame, z up, unless the field says otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from explorer.errors import UnknownNameError

VISION_VALUES = ("clear", "fog", "dust", "smoke", "dirt")
GAS_VALUES = ("flammable", "notFlammable")


@dataclass(frozen=True)
class Box:
    """An axis-aligned box. `min`, `max`: (3,) float64, metres."""

    min: np.ndarray
    max: np.ndarray

    def contains(self, points: np.ndarray, margin_m: float = 0.0) -> np.ndarray:
        """(n,) bool: which of the (n, 3) points lie inside the box grown by `margin_m`."""
        p = np.atleast_2d(points)
        return np.all((p >= self.min - margin_m) & (p <= self.max + margin_m), axis=1)

    @property
    def size(self) -> np.ndarray:
        return self.max - self.min

    @property
    def volume_m3(self) -> float:
        return float(np.prod(np.clip(self.size, 0.0, None)))


@dataclass(frozen=True)
class Hazard:
    """A hazardous box. A region that overlaps it takes its values once a sensor has reported them.

    `gas` is "flammable" / "notFlammable" or None (the hazard says nothing about gas); `vision` is one
    of VISION_VALUES or None.
    """

    name: str
    box: Box
    gas: str | None = None
    vision: str | None = None


@dataclass(frozen=True)
class RobotSpec:
    radius_m: float = 0.3
    max_speed_mps: float = 1.0
    endurance_s: float = 900.0


@dataclass(frozen=True)
class SensorSpec:
    """The 360 degree time-of-flight camera (the paper's Dragonfly)."""

    range_m: float = 10.0
    h_fov_deg: float = 360.0
    v_fov_deg: float = 90.0
    h_res_deg: float = 1.0
    v_res_deg: float = 1.0
    rate_hz: float = 5.0
    noise_std_m: float = 0.01


@dataclass(frozen=True)
class MissionPreset:
    """A named mission: `budget_s` is the flight-time limit (the paper's Problems 2-4), None = unlimited."""

    name: str
    budget_s: float | None = None


@dataclass(frozen=True)
class TunnelSpec:
    start: str
    end: str
    width_m: float
    height_m: float


@dataclass(frozen=True)
class ChamberSpec:
    at: str
    size_m: tuple[float, float, float]


@dataclass(frozen=True)
class NetworkSpec:
    """A procedural tunnel network, meshed at load time. `nodes` maps a name to a (3,) position."""

    seed: int
    nodes: dict[str, tuple[float, float, float]]
    tunnels: tuple[TunnelSpec, ...]
    chambers: tuple[ChamberSpec, ...] = ()
    roughness_m: float = 0.0


@dataclass
class Scene:
    """A loaded scene. `vertices`: (n, 3) float64; `faces`: (m, 3) int64 indices into `vertices`."""

    name: str
    description: str
    vertices: np.ndarray
    faces: np.ndarray
    start: np.ndarray
    bounds_min: np.ndarray
    bounds_max: np.ndarray
    hazards: tuple[Hazard, ...] = ()
    robot: RobotSpec = field(default_factory=RobotSpec)
    sensor: SensorSpec = field(default_factory=SensorSpec)
    missions: dict[str, MissionPreset] = field(default_factory=dict)
    network: NetworkSpec | None = None
    source: Path | None = None

    @property
    def bounds(self) -> Box:
        return Box(self.bounds_min, self.bounds_max)

    def budget_for(self, preset: str | None, budget_s: float | None = None) -> float | None:
        """The budget a mission flies with: `budget_s` when given, else the preset's (None: the battery
        alone). An unknown preset is an UnknownNameError that lists this scene's presets."""
        if preset is not None and preset not in self.missions:
            raise UnknownNameError(f"preset of scene {self.name!r}", preset, list(self.missions))
        if budget_s is not None:
            return budget_s
        return self.missions[preset].budget_s if preset is not None else None
