"""Motion planning on the occupancy map with OMPL (paper section V: RRT-Connect; SetMPQuery, CallMP).

The state space is the drone's position in R^3 bounded by the known part of the map (unknown space
is never valid, so sampling beyond it only wastes time). Validity is a byte look-up in a snapshot of
the map's valid voxels (`validity.py`); OMPL checks motions every quarter voxel. A found path is
simplified and smoothed by OMPL's simplifier, then re-checked at a quarter voxel against the same
snapshot; if smoothing broke validity, the unsimplified path is kept instead.

Roomy paths: a path planned at the required clearance runs along the walls wherever the way is
shortest, and the next scan's noisy returns there narrow the clearance by a few centimetres, so the
flight stops and re-plans (at a tight spot in gen-small-106 each re-plan moved the conflict a few
centimetres on, and Navigate gave up after five). With `prefer_room`, a query is first planned in the
space with more clearance (the start's and goal's own neighbourhoods excepted, where the drone is and
must go), for a share of the time limit; only where that finds no path is it planned at the required
clearance (the numbers are `NavParams.roomy_*`). Execution still checks the required clearance, so the
extra margin is slack that noise eats before the path conflicts.

Planners are chosen by name from `PLANNERS` (every OMPL geometric planner the bindings expose).

Determinism: OMPL draws every sampler's seed from one process-wide generator, so seeding it once per
process made a mission's plans depend on every query the process had run before (the same seed flew
a different mission as the second one in a server or a worker: coverage 0.71, then 0.53, then 0.44).
Each query now re-seeds that generator from (planner seed, query number) just before OMPL creates
its samplers, under a lock, so query k of a mission gets the same random numbers in any process.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from explorer.common.clock import compute_time
from explorer.errors import UnknownNameError
from explorer.log import get_logger
from explorer.planning.validity import ValidityChecker, ValiditySnapshot, densify, path_length

log = get_logger(__name__)
ou.setLogLevel(ou.LOG_WARN)

_PLANNER_NAMES = ("RRTConnect", "RRT", "RRTstar", "InformedRRTstar", "SORRTstar", "AORRTC", "BITstar",
                  "PRM", "PRMstar", "KPIECE1", "BKPIECE1", "LBKPIECE1", "FMT", "BFMT")
PLANNERS: dict[str, type] = {name: getattr(og, name) for name in _PLANNER_NAMES if hasattr(og, name)}
# Held from re-seeding until the query's last sample: OMPL's seed generator is process-wide.
_OMPL_RNG_LOCK = threading.Lock()
# Motion checks every quarter voxel, in OMPL and in the re-check alike: the re-check then samples the
# same points OMPL checked on its own edges (same segment count) and catches what simplification broke.
CHECK_STEP_VOXELS = 0.25
# Deterministic mode bounds a query by validity checks instead of wall-clock seconds: a time limit of t
# allows t * DETERMINISTIC_CHECKS_PER_S checks. On a loaded machine a timed simplification stopped
# earlier and the same seed flew another path; a count stops at the same check under any load. The rate
# is the fastest measured on a quiet 2-core machine (mine problem-1 and mine-loops problem-5 queries:
# 0.3-1.06 M checks/s), so a counted query never stops before a timed one would there.
DETERMINISTIC_CHECKS_PER_S = 1_000_000


def planner_class(name: str) -> type:
    """The OMPL planner class registered as `name`; UnknownNameError lists the known names."""
    try:
        return PLANNERS[name]
    except KeyError:
        raise UnknownNameError("planner", name, list(PLANNERS)) from None


class PlanStatus(Enum):
    EXACT = "exact"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"
    TIMEOUT = "timeout"
    NOT_FOUND = "not_found"
    ERROR = "error"


@dataclass
class PlanResult:
    """path: (k, 3) float64 waypoints in metres from start to goal (empty unless status is EXACT)."""

    status: PlanStatus
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    planning_time_s: float = 0.0
    length_m: float = 0.0
    message: str = ""
    validity_checks: int = 0

    @property
    def ok(self) -> bool:
        return self.status is PlanStatus.EXACT


@dataclass(frozen=True)
class MPQuery:
    """One motion-planning query (the paper's SetMPQuery). Positions (3,) metres.

    range_m: the planner's step size (longest edge it adds), None = OMPL's default for the space.
    simplify_time_s: time allowed for simplification and smoothing.
    """

    start: np.ndarray
    goal: np.ndarray
    time_limit_s: float = 0.5
    range_m: float | None = None
    simplify_time_s: float = 0.05


def set_mp_query(start: np.ndarray, goal: np.ndarray, time_limit_s: float = 0.5, range_m: float | None = None,
                 simplify_time_s: float = 0.05) -> MPQuery:
    """SetMPQuery: bundle the start (the drone's state), goal, planning time and step size."""
    return MPQuery(np.asarray(start, dtype=np.float64).reshape(3).copy(),
                   np.asarray(goal, dtype=np.float64).reshape(3).copy(),
                   float(time_limit_s), range_m, float(simplify_time_s))


class MotionPlanner:
    """OMPL planning on a VoxelMap for a sphere of `robot_radius_m` (see the module docstring).

    The map is read at each query (a fresh snapshot), so one planner serves a whole mission.
    """

    def __init__(self, vmap, robot_radius_m: float, safety_margin_m: float = 0.1, planner: str = "RRTConnect",
                 time_limit_s: float = 0.5, seed: int = 0, range_m: float | None = 2.0,
                 discretisation_allowance_m: float | None = None, deterministic: bool = False) -> None:
        self.planner_name = planner
        self._planner_cls = planner_class(planner)
        self.vmap = vmap
        self.validity = ValidityChecker(vmap, robot_radius_m, safety_margin_m, discretisation_allowance_m)
        self.time_limit_s = float(time_limit_s)
        self.range_m = range_m
        self.seed = int(seed)
        self.deterministic = deterministic  # bound queries by validity checks, not seconds (see above)
        self.planner_calls = 0
        self.validity_checks = 0
        self.roomy: ValidityChecker | None = None
        self.roomy_time_share = 0.0
        self.roomy_endpoint_m = 0.0
        self.roomy_paths = 0  # queries answered in the roomy space / at the required clearance only
        self.tight_paths = 0

    def prefer_room(self, roomy: ValidityChecker, time_share: float, endpoint_m: float) -> None:
        """Plan every query in `roomy` first (the required validity with more clearance and the same
        extra conditions) for `time_share` of its time limit, with the required validity within
        `endpoint_m` (a box's half-width, metres) of the start and the goal; fall back to `validity`."""
        self.roomy, self.roomy_time_share, self.roomy_endpoint_m = roomy, float(time_share), float(endpoint_m)

    def note_update(self, update) -> None:
        """Tell the validity checkers what a map insertion changed (see `ValidityChecker.note_update`)."""
        self.validity.note_update(update)
        if self.roomy is not None:
            self.roomy.note_update(update)

    @property
    def robot_radius_m(self) -> float:
        return self.validity.robot_radius_m

    def is_valid(self, points: np.ndarray) -> np.ndarray:
        """(n,) bool: which (n, 3) points are valid drone positions in the live map."""
        return self.validity.is_valid(points)

    def query(self, start: np.ndarray, goal: np.ndarray, time_limit_s: float | None = None) -> MPQuery:
        """SetMPQuery with this planner's defaults."""
        return set_mp_query(start, goal, self.time_limit_s if time_limit_s is None else time_limit_s,
                            self.range_m)

    def plan(self, start: np.ndarray, goal: np.ndarray, time_limit_s: float | None = None) -> PlanResult:
        """A valid path from `start` to `goal` ((3,) metres), or a typed failure."""
        return self.solve(self.query(start, goal, time_limit_s))

    def solve(self, q: MPQuery) -> PlanResult:
        """CallMP: run the query. Never raises for planning failures (they are PlanStatus values)."""
        t0 = compute_time()
        self.planner_calls += 1
        counter = [0]
        try:
            result = self._solve(q, counter)
        except Exception as exc:  # an OMPL error must not take the mission down
            log.exception("planner %s failed", self.planner_name)
            result = PlanResult(PlanStatus.ERROR, message=f"{type(exc).__name__}: {exc}")
        result.planning_time_s = compute_time() - t0
        result.validity_checks = counter[0]
        self.validity_checks += counter[0]
        log.debug("plan %s -> %s in %.1f ms (%d checks): %s", self.planner_name, result.status.name,
                  1e3 * result.planning_time_s, counter[0], result.message)
        return result

    def _solve(self, q: MPQuery, counter: list[int]) -> PlanResult:
        snap = self.validity.snapshot()
        counter[0] += 2
        if not snap.is_valid(q.start[None])[0]:
            return PlanResult(PlanStatus.INVALID_START, message=f"start {np.round(q.start, 2).tolist()} "
                              "is not known free with enough clearance")
        if not snap.is_valid(q.goal[None])[0]:
            return PlanResult(PlanStatus.INVALID_GOAL, message=f"goal {np.round(q.goal, 2).tolist()} "
                              "is not known free with enough clearance")
        time_limit_s = q.time_limit_s
        if self.roomy is not None:
            share = self.roomy_time_share
            roomy = self._solve_roomy(q, share * q.time_limit_s, counter)
            if roomy.ok:
                self.roomy_paths += 1
                roomy.message += " (roomy)"
                return roomy
            self.tight_paths += 1
            time_limit_s = (1.0 - share) * q.time_limit_s
        return self._solve_in(snap, q, time_limit_s, counter, attempt=0)

    def _solve_roomy(self, q: MPQuery, time_limit_s: float, counter: list[int]) -> PlanResult:
        """The query in the roomy checker's snapshot, with the required validity around its start and goal
        for the query's duration (patched in place and restored: a copy of a large world's snapshot per
        query would cost more than the query)."""
        assert self.roomy is not None
        snap = self.roomy.snapshot()
        reach = int(np.ceil(self.roomy_endpoint_m / snap.resolution_m))
        patched = []
        for point in (q.start, q.goal):
            centre = np.floor((point - snap.corner) / snap.resolution_m).astype(np.int64)
            a = np.maximum(centre - reach, 0)
            b = np.minimum(centre + reach, snap.shape - 1)
            if np.any(b < a):
                continue
            box = (slice(a[0], b[0] + 1), slice(a[1], b[1] + 1), slice(a[2], b[2] + 1))
            patched.append((box, snap.mask[box].copy()))
            snap.mask[box] |= self.validity.valid_box(a + snap.lo, b + snap.lo)  # inside the grid, as snap is
        try:
            if not snap.is_valid(np.stack([q.start, q.goal])).all():  # outside the roomy snapshot's box
                return PlanResult(PlanStatus.INVALID_START, message="start or goal outside the roomy space")
            return self._solve_in(snap, q, time_limit_s, counter, attempt=1)
        finally:
            for box, kept in reversed(patched):
                snap.mask[box] = kept

    def _solve_in(self, snap: ValiditySnapshot, q: MPQuery, time_limit_s: float, counter: list[int],
                  attempt: int) -> PlanResult:
        """The direct line or an OMPL path from q.start to q.goal valid in `snap`, within `time_limit_s`.
        `attempt` numbers the tries of one query (0: at the required clearance), each with its own seed."""
        direct = np.stack([q.start, q.goal])
        if self._dense_ok(snap, direct, counter):
            return PlanResult(PlanStatus.EXACT, direct, length_m=path_length(direct), message="direct")
        with _OMPL_RNG_LOCK:
            _seed_ompl(query_seed(self.seed, self.planner_calls, attempt))
            ss, space = self._setup(snap, q, counter)
            status = ss.solve(self._termination(time_limit_s, counter))
            if not ss.haveExactSolutionPath():
                timed_out = status.getStatus() in (ob.PlannerStatus.TIMEOUT,
                                                   ob.PlannerStatus.APPROXIMATE_SOLUTION)
                return PlanResult(PlanStatus.TIMEOUT if timed_out else PlanStatus.NOT_FOUND,
                                  message=f"OMPL {self.planner_name}: {status.asString()} "
                                  f"within {time_limit_s:.2f} s")
            raw = _path_array(ss.getSolutionPath())
            ss.simplifySolution(self._termination(q.simplify_time_s, counter))
            smooth = _path_array(ss.getSolutionPath())
        for path, how in ((smooth, "simplified"), (raw, "unsimplified (smoothing broke validity)")):
            path = _pin_ends(path, q)
            if self._dense_ok(snap, path, counter):
                return PlanResult(PlanStatus.EXACT, path, length_m=path_length(path), message=how)
        return PlanResult(PlanStatus.NOT_FOUND, message="planner path failed the dense re-check")

    def _setup(self, snap: ValiditySnapshot, q: MPQuery, counter: list[int]):
        space = ob.RealVectorStateSpace(3)
        lo, hi = snap.bounds
        bounds = ob.RealVectorBounds(3)
        for axis in range(3):
            bounds.setLow(axis, float(lo[axis]))
            bounds.setHigh(axis, float(hi[axis]))
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(snap.make_callback(counter))
        si = ss.getSpaceInformation()
        step_m = CHECK_STEP_VOXELS * snap.resolution_m
        si.setStateValidityCheckingResolution(step_m / space.getMaximumExtent())
        start, goal = space.allocState(), space.allocState()
        for axis in range(3):
            start[axis] = float(q.start[axis])
            goal[axis] = float(q.goal[axis])
        ss.setStartAndGoalStates(start, goal)
        planner = self._planner_cls(si)
        if q.range_m is not None and hasattr(planner, "setRange"):
            planner.setRange(float(q.range_m))
        ss.setPlanner(planner)
        self._keep = (space, bounds, start, goal, planner)  # OMPL holds references to these
        return ss, space

    def _termination(self, seconds: float, counter: list[int]) -> ob.PlannerTerminationCondition:
        """OMPL's stop condition for `seconds`: the wall clock, or in deterministic mode a budget of
        validity checks counted in counter[0] (see DETERMINISTIC_CHECKS_PER_S)."""
        if not self.deterministic:
            return ob.timedPlannerTerminationCondition(seconds)
        stop_at = counter[0] + int(seconds * DETERMINISTIC_CHECKS_PER_S)
        return ob.PlannerTerminationCondition(lambda: counter[0] >= stop_at)

    @staticmethod
    def _dense_ok(snap: ValiditySnapshot, path: np.ndarray, counter: list[int]) -> bool:
        samples = densify(path, CHECK_STEP_VOXELS * snap.resolution_m)
        counter[0] += len(samples)
        return bool(snap.is_valid(samples).all())


def query_seed(seed: int, call: int, attempt: int = 0) -> int:
    """OMPL's seed for try `attempt` of query number `call` of a planner seeded `seed`: positive (OMPL
    ignores 0), different for neighbouring seeds, calls and tries, the same in every process."""
    return (int(seed) * 1_000_003 + int(call) * 7919 + int(attempt) * 104_729) % 2_147_483_629 + 1


def _seed_ompl(seed: int) -> None:
    """Re-seed OMPL's process-wide seed generator. OMPL logs an error when samplers were made before
    (they keep their own sequences; ours are made afresh per query, after this), so it is muted."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(seed)
    finally:
        ou.setLogLevel(level)


def _path_array(path) -> np.ndarray:
    """(k, 3) float64 of an OMPL PathGeometric."""
    n = path.getStateCount()
    rows = [[path.getState(i)[a] for a in range(3)] for i in range(n)]
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def _pin_ends(path: np.ndarray, q: MPQuery) -> np.ndarray:
    """The path with its ends exactly at the query's start and goal (OMPL may round them)."""
    out = path.copy()
    out[0], out[-1] = q.start, q.goal
    return out
