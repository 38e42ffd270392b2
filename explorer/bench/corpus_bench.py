"""What the corpus benchmark (`explorer bench --corpus`: every strategy on every scene of a corpus split,
with no budget, the battery only) measures beyond Table I; `explorer.bench.fly` measures it for every
mission of a sweep.

Per mission it measures what completion is judged by: coverage of the feasible space, the end reason,
the frontier left in the drone's own map at the end (and how much of it lies where the drone could
have flown and seen, by ground truth: scoring only), home, hazards entered, path length, time, and
pacing (`pacing_count`). A flight is one goal: re-plans towards the goal under way are part of it.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass, field

import numpy as np

from explorer.common.events import Event, MapUpdateEvent, PlanEvent, StatusEvent
from explorer.common.results import Phase

PACING_RADIUS_M = 1.0  # a flight whose goal is this close to an earlier flight's goal ...
PACING_GAIN_M3 = 0.5  # ... and that added less than this to the known volume, is pacing


@dataclass(frozen=True)
class Flight:
    """One planned flight: `goal` (3,) metres, simulated `time_s` of its plan, and `gain_m3`, the known
    volume (free + occupied) the map gained from this plan to the next one (or to the end)."""

    goal: tuple[float, float, float]
    time_s: float
    gain_m3: float


def flights_from_events(events: Iterable[Event], same_goal_m: float = PACING_RADIUS_M) -> list[Flight]:
    """The exploring flights of a mission's events: one per Navigate call, from its first exact plan
    (`PlanEvent.call_plan` tells a call's first plan from the retries and re-plans that continue it,
    whose goal a re-plan may have moved; events without it fall back to the goal: a plan within
    `same_goal_m` of the flight under way continues it). The known volume is read from the
    MapUpdateEvents. The way home (from the StatusEvent that says the drone is returning) is no
    exploring flight: it goes back through known space by design, through the waypoints it was sent
    to on the way out."""
    known = 0.0
    goal: np.ndarray | None = None
    started_s, known_at_start = 0.0, 0.0
    new_call = False
    out: list[Flight] = []
    for event in events:
        if isinstance(event, StatusEvent) and event.phase == Phase.RETURNING:
            break
        if isinstance(event, MapUpdateEvent):
            known = float(event.free_volume_m3 + event.occupied_volume_m3)
        elif isinstance(event, PlanEvent):
            new_call = new_call or event.call_plan == 1
            if event.status != "EXACT":
                continue
            new_goal = np.asarray(event.goal, dtype=np.float64).reshape(3)
            if event.call_plan:
                if not new_call:
                    continue
                new_call = False
            elif goal is not None and float(np.linalg.norm(new_goal - goal)) <= same_goal_m:
                continue
            if goal is not None:
                out.append(Flight(tuple(goal.tolist()), started_s, known - known_at_start))  # type: ignore[arg-type]
            goal, started_s, known_at_start = new_goal, float(event.time_s), known
    if goal is not None:
        out.append(Flight(tuple(goal.tolist()), started_s, known - known_at_start))  # type: ignore[arg-type]
    return out


PLATEAU_GAIN = 0.005  # coverage gained over a stretch of the mission below which it is a plateau


def longest_plateau_s(curve: Iterable[tuple[float, float]], min_gain: float = PLATEAU_GAIN) -> float:
    """The longest stretch of a coverage curve ((time_s, coverage) pairs, time ascending) over which
    coverage rose by less than `min_gain`: the drone flew without seeing anything new. Some of it is
    the flight between two regions; the longest one says how long the worst such flight was. The
    curve counts up to its last gain: the way home after it sees nothing new by design."""
    points = np.asarray(list(curve), dtype=np.float64).reshape(-1, 2)
    if len(points) < 2:
        return 0.0
    t, coverage = points[:, 0], np.maximum.accumulate(points[:, 1])
    end = int(np.searchsorted(coverage, coverage[-1], side="left")) + 1
    t, coverage = t[:end], coverage[:end]
    # for each start, the last sample still within min_gain of it (coverage only grows)
    last = np.searchsorted(coverage, coverage + min_gain, side="left") - 1
    return float(np.max(t[last] - t))


def pacing_count(flights: list[Flight], radius_m: float = PACING_RADIUS_M, gain_m3: float = PACING_GAIN_M3) -> int:
    """Flights whose goal lies within `radius_m` of an earlier flight's goal and that gained less than
    `gain_m3` of known volume: the drone went back to where it had already been sent, for nothing.
    (Re-plans to the goal under way are one flight: see `flights_from_events`.)"""
    count = 0
    goals = np.array([f.goal for f in flights], dtype=np.float64).reshape(-1, 3)
    for i, flight in enumerate(flights):
        if i and flight.gain_m3 < gain_m3 and np.min(np.linalg.norm(goals[:i] - goals[i], axis=1)) <= radius_m:
            count += 1
    return count


@dataclass
class CorpusRow:
    """One mission of the corpus benchmark. Volumes m3, times simulated seconds, lengths metres."""

    scene: str
    split: str
    strategy: str
    seed: int = 0
    coverage: float = 0.0
    end_reason: str = ""
    explored_early: bool = False
    frontier_voxels_left: int = 0
    frontier_voxels_reachable: int = 0  # of them, next to unknown feasible space (ground truth: scoring only)
    frontier_voxels_reachable_at_turn: int | None = None  # the same when exploring ended (before the way home)
    frontier_reachable_by_fate: dict = field(default_factory=dict)  # reachable ones by why they were left
    returned_home: bool = False
    hazards_entered: int = 0  # blocking hazard boxes the trajectory passed through
    entered_infeasible: bool = False
    path_length_m: float = 0.0
    exploration_time_s: float = 0.0
    battery_left_s: float = 0.0
    flights: int = 0
    pacing_count: int = 0
    feasible_m3: float = 0.0
    wall_time_s: float = 0.0
    path_over_oracle: float | None = None  # the flown path over the full-knowledge oracle's tour (scoring)
    longest_plateau_s: float | None = None  # the longest stretch without a coverage gain (longest_plateau_s)
    error: str = ""
    extra: dict = field(default_factory=dict)  # "flights": [[x, y, z, time_s, gain_m3]], to recount pacing

    def to_dict(self) -> dict:
        return asdict(self)


def hazards_entered(trajectory: np.ndarray, scene, step_m: float = 0.1) -> int:
    """How many of the scene's blocking hazard boxes the (k, 4) trajectory (t, x, y, z) passed through."""
    from explorer.sim.ground_truth import blocks_robot

    pts = np.asarray(trajectory, dtype=np.float64).reshape(-1, 4)[:, 1:]
    if not len(pts):
        return 0
    samples = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step_m)))
        samples.append(a + (b - a) * (np.arange(1, n + 1)[:, None] / n))
    every = np.vstack(samples)
    return sum(1 for hz in scene.hazards if blocks_robot(hz) and bool(hz.box.contains(every).any()))


def _observe(events: Iterator[Event]) -> Iterator[Event]:
    """Only the events pacing needs are kept (a scan event holds a point cloud)."""
    for event in events:
        if isinstance(event, MapUpdateEvent | PlanEvent | StatusEvent):
            yield event


def fly_corpus_one(job: tuple[str, str, str, int]) -> CorpusRow:
    """One whole mission of corpus scene `job[0]` (split job[1], strategy job[2], seed job[3]) in this
    process, measured as the corpus table measures it (the completion invariant's test flies these).
    A scene that cannot be loaded gives a row with its `error`."""
    from explorer.errors import UserError
    from explorer.mission.config import MissionConfig
    from explorer.mission.mission import Mission
    from explorer.scene import load_scene

    name, split, strategy, seed = job
    row = CorpusRow(scene=name, split=split, strategy=strategy, seed=seed)
    t0 = time.perf_counter()
    try:
        scene = load_scene(f"corpus:{name}")
    except UserError as exc:
        row.error = str(exc)
        return row
    mission = Mission(scene, MissionConfig(strategy=strategy, budget_s=None, seed=seed))
    kept = list(_observe(mission.run()))
    m = mission.metrics()
    idx = mission.world.frontiers.frontier_voxel_indices()
    flights = flights_from_events(kept)
    row.coverage, row.end_reason, row.returned_home = m.coverage, m.end_reason, m.returned_home
    row.frontier_voxels_left, row.frontier_voxels_reachable = int(len(idx)), mission.reachable_frontier(idx)
    row.explored_early = m.explored_early
    row.frontier_voxels_reachable_at_turn = m.frontier_reachable_at_turn
    row.frontier_reachable_by_fate = m.frontier_reachable_left
    row.hazards_entered = hazards_entered(mission.trajectory, scene)
    row.entered_infeasible = m.entered_hazard
    row.path_length_m, row.exploration_time_s, row.battery_left_s = m.path_length_m, m.exploration_time_s, \
        m.battery_left_s
    row.flights, row.pacing_count = len(flights), pacing_count(flights)
    row.path_over_oracle = m.path_over_oracle
    row.longest_plateau_s = longest_plateau_s(m.coverage_curve)
    row.extra = {"flights": [[*f.goal, f.time_s, f.gain_m3] for f in flights]}
    row.feasible_m3 = float(mission.truth.feasible_free_volume_m3)
    row.wall_time_s = time.perf_counter() - t0
    return row


def expected_cost(name: str) -> int:
    """A rank of how long a scene's missions take: generated small, mesh scenes, medium, large."""
    for rank, prefix in ((0, "gen-small-"), (2, "gen-medium-"), (3, "gen-large-")):
        if name.startswith(prefix):
            return rank
    return 1
