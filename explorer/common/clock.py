"""The mission's clocks: the simulated clock (`SimClock`) and the drone's compute clock, the CPU time
of the calling thread, in seconds.

Why not wall-clock time: the simulated clock advances by the drone's thinking (frontier detection,
reasoning, motion planning), as the paper's exploration time does, and the thinking share is a headline
metric. Wall-clock time charges the drone for whatever else the machine runs at that moment (a second
mission of the bench on a 2-core machine, the console, a test run), so the same seed flew a different
mission under load. The thread's CPU time is the compute the decision itself needed. Every part that
thinks runs on the calling thread (numba kernels are compiled without `parallel`, OMPL's RRT-Connect and
clingo's default configuration use one thread), so nothing of it is left uncounted. How long a mission
takes to simulate (`wall_time_s`) is still measured in wall-clock time.
"""

from __future__ import annotations

import time
from enum import StrEnum

compute_time = time.thread_time


class SimClock:
    """The mission's simulated clock (seconds); any object with `time_s` and `advance(dt)` will do."""

    def __init__(self, time_s: float = 0.0) -> None:
        self.time_s = float(time_s)

    def advance(self, seconds: float) -> float:
        self.time_s += float(seconds)
        return self.time_s


class ComputeKind(StrEnum):
    """What the drone spent compute on (the paper's Table I splits exploration time so)."""

    FRONTIERS = "frontiers"  # FindFrontier, SetGoal
    REGIONS = "regions"  # EvalRgn, NewEntry: segmenting regions and keeping the graph in step
    REASONING = "reasoning"  # NextBestRgn / BestRgnHome with the costs they need, a baseline's ranking
    PLANNING = "planning"  # CallMP, and the grid fields CheckPower reads the way home from


class MissionClock(SimClock):
    """The mission's one clock: simulated time, and the compute spent by kind.

    `think_time_s`: None = the drone hovers for the measured compute time of each thought (the paper
    counts thinking in its exploration time); a number = that fixed time per thought instead
    (deterministic mode: a seed gives the same mission on any machine under any load).
    `compute_s[kind]`: measured compute seconds (CPU time) by kind, whether the drone hovered for it
    or computed while flying; `thought_s[kind]`: the simulated seconds it hovered for it.
    """

    def __init__(self, think_time_s: float | None = None, time_s: float = 0.0) -> None:
        super().__init__(time_s)
        self.think_time_s = think_time_s
        self.compute_s: dict[ComputeKind, float] = dict.fromkeys(ComputeKind, 0.0)
        self.thought_s: dict[ComputeKind, float] = dict.fromkeys(ComputeKind, 0.0)

    @property
    def deterministic(self) -> bool:
        return self.think_time_s is not None

    def spent(self, kind: ComputeKind, compute_s: float) -> None:
        """Compute done while the drone flies on (the frontier tracker's updates): counted, not hovered."""
        self.compute_s[kind] += compute_s

    def think(self, kind: ComputeKind, compute_s: float) -> float:
        """Compute the drone hovers for: counted; returns the simulated seconds to hover (the fixed think
        time, or the measured compute). The caller hovers the drone and advances this clock by it."""
        self.compute_s[kind] += compute_s
        seconds = self.think_time_s if self.think_time_s is not None else compute_s
        self.thought_s[kind] += seconds
        return seconds
