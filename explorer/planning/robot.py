"""The drone as a mission flies it: its body and battery, its sensors, the mission clock, its motion
planner and what Navigate keeps between flights. Nothing here knows the scene: the drone knows only
its specs (`RobotSpec`, `SensorSpec`, carried by the drone and the sensor) and what it sensed."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from explorer.common.clock import ComputeKind, MissionClock
from explorer.common.commands import OperatorCommands
from explorer.planning.affordable import AffordablePart
from explorer.planning.motion_planner import MotionPlanner
from explorer.planning.params import NavParams
from explorer.sim.drone import Drone
from explorer.sim.sensor import ToFSensor


@dataclass
class NavStats:
    """Where one flight's (or the whole mission's) effort went. Compute times are CPU seconds; the
    execution time is simulated flight."""

    frontier_time_s: float = 0.0
    planning_time_s: float = 0.0
    execution_time_s: float = 0.0
    think_time_s: float = 0.0
    geodesic_time_s: float = 0.0
    planner_calls: int = 0
    replans: int = 0
    validity_checks: int = 0
    scans: int = 0

    def add(self, other: NavStats) -> None:
        for f in fields(self):
            setattr(self, f.name, getattr(self, f.name) + getattr(other, f.name))


@dataclass
class FrontierFeed:
    """When the last FrontiersEvent went out (simulated and wall-clock time) and whether the map changed
    since: the console's view of the frontiers is kept current without reading the lazy tracker at
    every scan (see NavParams.frontiers_event_period_s)."""

    last_event_s: float = -np.inf
    last_event_wall_s: float = -np.inf
    stale: bool = False


@dataclass
class NavLog:
    """What Navigate keeps between flights: the mission's totals, the affordable parts of the flights
    CheckPower refused from where the drone is, and the frontier feed."""

    stats: NavStats = field(default_factory=NavStats)
    refused_parts: list[AffordablePart] = field(default_factory=list)
    feed: FrontierFeed = field(default_factory=FrontierFeed)

    def parts_from(self, position: np.ndarray) -> list[AffordablePart]:
        """The affordable parts of the flights refused at `position` (older ones start elsewhere)."""
        here = np.asarray(position, dtype=np.float64)
        return [p for p in self.refused_parts if np.linalg.norm(p.start - here) < 0.1]


@dataclass
class Robot:
    """drone: body, battery and pose; sensor: the ToF camera and gas detector; clock: simulated time and
    the compute spent by kind; planner: the onboard motion planner (its validity holds the no-fly
    zones); home: (3,) metres, where the mission must end; params: how it navigates; commands: the
    operator's abort and recall; log: Navigate's bookkeeping; trajectory: (t_s, x, y, z) of every
    configuration flown."""

    drone: Drone
    sensor: ToFSensor
    clock: MissionClock
    planner: MotionPlanner
    home: np.ndarray
    params: NavParams = field(default_factory=NavParams)
    commands: OperatorCommands = field(default_factory=OperatorCommands)
    log: NavLog = field(default_factory=NavLog)
    trajectory: list[tuple[float, float, float, float]] = field(default_factory=list)

    @property
    def position(self) -> np.ndarray:
        return self.drone.position

    def think(self, kind: ComputeKind, compute_s: float) -> float:
        """The drone hovers while it thinks: the clock and the battery pay the think time of `compute_s`
        CPU seconds of `kind` (fixed or measured, see MissionClock). Returns the seconds hovered."""
        seconds = self.clock.think(kind, compute_s)
        if seconds > 0:
            self.drone.hover(seconds)
            self.clock.advance(seconds)
        return seconds

    def record_pose(self) -> None:
        p = self.drone.position
        self.trajectory.append((self.clock.time_s, float(p[0]), float(p[1]), float(p[2])))

    def trajectory_array(self) -> np.ndarray:
        """(k, 4): t_s, x, y, z of every configuration flown."""
        return np.asarray(self.trajectory, dtype=np.float64).reshape(-1, 4)
