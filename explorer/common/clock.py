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

compute_time = time.thread_time


class SimClock:
    """The mission's simulated clock (seconds); any object with `time_s` and `advance(dt)` will do."""

    def __init__(self, time_s: float = 0.0) -> None:
        self.time_s = float(time_s)

    def advance(self, seconds: float) -> float:
        self.time_s += float(seconds)
        return self.time_s
