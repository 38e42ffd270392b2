"""The exploration memory: what the mission has decided and tried, as opposed to what the drone knows
of the world (`explorer.world.WorldModel`). Which regions are explored, unreachable or left at a
hazard, which goals were visited, failed or banned, what CheckPower refused, which regions were
inspected for their hazard readings."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from explorer.planning import NavOutcome


def goal_key(target: np.ndarray, radius_m: float) -> tuple[int, int, int]:
    """Goals are counted per cell of `radius_m`, so that a frontier that persists in the same place
    counts as the same goal."""
    x, y, z = (int(v) for v in np.round(np.asarray(target, dtype=np.float64) / radius_m))
    return x, y, z


@dataclass
class GoalMemory:
    """Frontier goals flown to (`visited`), failed (`failures`, per cell of `radius_m`) and `banned`
    (never a goal again): two goals within `radius_m` are the same goal."""

    radius_m: float = 1.5
    visited: list[np.ndarray] = field(default_factory=list)
    banned: list[np.ndarray] = field(default_factory=list)
    failures: Counter = field(default_factory=Counter)

    def is_banned(self, point: np.ndarray) -> bool:
        return any(np.linalg.norm(point - b) < self.radius_m for b in self.banned)

    def ban(self, target: np.ndarray) -> None:
        self.banned.append(np.asarray(target, dtype=np.float64))

    def note_visit(self, outcome: NavOutcome, stale: bool = False) -> None:
        """A frontier goal the drone flew to. Banned when the flight was `stale` (it turned too little
        unknown space into known space: the camera saw the frontier from its viewpoint and could not
        resolve it, and a second flight there would gain as little), or when the drone was sent there
        twice (a floor pocket, a sensor blind cone, a speck that comes back with the range noise), so
        the drone never paces between such goals."""
        goal = outcome.goal
        if goal is None or goal.cluster_id is None:
            return
        target = np.asarray(goal.target, dtype=np.float64)
        if stale or any(np.linalg.norm(target - v) < self.radius_m for v in self.visited):
            self.banned.append(target)
        self.visited.append(target)

    def note_failure(self, target: np.ndarray) -> None:
        """PathNotFound for a goal at `target`: a goal that fails twice is banned for the rest of the
        mission, so the drone never oscillates between two failing goals."""
        key = goal_key(target, self.radius_m)
        self.failures[key] += 1
        if self.failures[key] >= 2:
            self.ban(target)


@dataclass
class ExplorationMemory:
    """explored: regions RegionExplored marked; explore_calls: how often Explore ran on each (a region
    is never explored twice); unreachable: regions whose frontiers could not be flown to, or that
    CheckPower refused; left_hazardous: regions whose Explore ended on a hazard sensed inside;
    flown_regions: regions the drone has been in (routes home may pass them); goals: the frontier
    goals tried; battery_refusals: goals CheckPower refused (what is left may be out of reach, not
    done); beyond_battery: {region: (metres there and home, metres affordable)} for the regions the
    last decision found surely out of the battery's reach; inspections: approaches per region to read
    an unknown hazard; decisions and last_decision: the reasoner's count and its latest answer;
    preferred: the region the operator asked to explore next (until it is explored)."""

    explored: set[str] = field(default_factory=set)
    explore_calls: Counter = field(default_factory=Counter)
    unreachable: set[str] = field(default_factory=set)
    left_hazardous: set[str] = field(default_factory=set)
    flown_regions: set[str] = field(default_factory=set)
    goals: GoalMemory = field(default_factory=GoalMemory)
    battery_refusals: int = 0
    beyond_battery: dict[str, tuple[float, float]] = field(default_factory=dict)
    inspections: Counter = field(default_factory=Counter)
    decisions: int = 0
    last_decision: dict[str, Any] | None = None
    sweeps: int = 0
    preferred: str | None = None
