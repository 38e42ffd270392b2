"""The full-knowledge oracle of a scene: a short closed tour from home that sees the coverage goal.

What it assumes (and so what a ratio to it means):
- a drone that knows the whole scene beforehand (the ground truth), and sees only when it stops at a
  viewpoint: one noiseless scan of the scene's own sensor (range, field of view, resolution) there,
  nothing on the way (a real flight scans all along, so a mission can beat the oracle);
- that flies at the robot's max speed all along, turns on the spot, and spends no time thinking;
- viewpoints among the feasible robot centres (the robot fits there and reached it without entering a
  hazard), travel along shortest paths through those centres;
- coverage as the missions count it: the share of `explorer.mission.scoring.coverage_target` (the
  feasible free voxels more than half a voxel from the walls) that the scans mark free.

How (`compute_oracle`): candidate viewpoints one per `viewpoint_spacing_m` cell (`viewpoints`); what
each sees (`visibility`); two covers of `coverage_goal` of the target with home's own scan given, the
greedy partial set cover (`cover`) and a tour grown by insertion (`refine.insertion_cover`); on each, a
local search that drops, relocates, merges and slides viewpoints to shorten the tour while the cover
holds, the tour re-solved by OR-Tools (`refine`, `tour`) over geodesic costs (`travel`); the shorter
one solved again with guided local search; its legs pulled straight. Cached in memory and on disk
(`explorer.oracle.cache`).
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import asdict, dataclass

import numpy as np

from explorer.log import get_logger
from explorer.oracle import cache
from explorer.oracle.cover import CoverCounts, goal_count, greedy_cover
from explorer.oracle.refine import RefineParams, TourSearch, improve_tour, insertion_cover
from explorer.oracle.travel import build_travel_graph, polyline_length, shortcut_path
from explorer.oracle.viewpoints import candidate_voxels, nearest_feasible_centre, voxel_centres
from explorer.oracle.visibility import Visibility, visibility_sets
from explorer.scene.model import Scene
from explorer.sim.ground_truth import GroundTruth, compute_ground_truth, scene_key

log = get_logger(__name__)

_MEMORY: dict[str, OracleTour] = {}
_MEMORY_SIZE = 16


@dataclass(frozen=True)
class OracleParams:
    """What the oracle is computed with; every field is part of the cache key.

    coverage_goal:       share (0..1] of the coverage target the viewpoints must see together.
    viewpoint_spacing_m: side of the lattice cells that each hold one candidate viewpoint, metres.
    travel_coarsen:      travel-graph cells are this many ground-truth voxels a side (0.4 m at 0.2 m).
    tour_time_limit_s:   wall seconds of OR-Tools' guided local search on the final tour.
    refine_rounds:       rounds of the viewpoints' local search (each ends with a quick re-solve).
    refine_tries:        candidates tried per viewpoint move, best saving first.
    refine_min_gain_m:   a move must shorten the tour by more than this, metres.
    insertion_floor_m:   added to every detour when the insertion construction ranks candidates by
                         unseen voxels per metre, so that candidates on the way rank by what they add.
    """

    coverage_goal: float = 0.99
    viewpoint_spacing_m: float = 2.0
    travel_coarsen: int = 2
    tour_time_limit_s: float = 1.0
    refine_rounds: int = 4
    refine_tries: int = 128
    refine_min_gain_m: float = 0.05
    insertion_floor_m: float = 1.0

    def __post_init__(self) -> None:
        if not 0.0 < self.coverage_goal <= 1.0:
            raise ValueError(f"coverage_goal must be in (0, 1], got {self.coverage_goal}")
        if self.viewpoint_spacing_m <= 0 or self.tour_time_limit_s <= 0 or self.insertion_floor_m <= 0:
            raise ValueError("viewpoint_spacing_m, tour_time_limit_s and insertion_floor_m must be > 0")
        if self.travel_coarsen < 1 or self.refine_rounds < 0 or self.refine_tries < 1:
            raise ValueError("travel_coarsen and refine_tries must be >= 1, refine_rounds >= 0")


@dataclass
class OracleTour:
    """The oracle's tour of one scene. Distances in metres, times in seconds at `max_speed_mps`.

    viewpoints: (k + 1, 3) float64 world metres in visiting order, home first (the tour returns to it).
    leg_m:      (k + 1,) metres from viewpoint i to viewpoint i + 1 (the last leg: back home).
    path:       (m, 3) float32 world metres: the closed tour as flown (home ... home), legs pulled straight.
    curve_m:    (k + 2, 2) float64 [metres flown, coverage reached] at home, at each viewpoint, back home.
    coverage:   share of the coverage target the tour's scans see (>= coverage_goal unless no
                candidate sees that much: then `reachable_coverage`, all that any candidate sees).
    home_coverage: share home's own scan sees; candidates: how many lattice viewpoints were cast;
    greedy_viewpoints: the size of the greedy set cover (before the tour's local search);
    compute_time_s: wall seconds the tour took (ground truth not counted).
    """

    tour_m: float
    viewpoints: np.ndarray
    leg_m: np.ndarray
    path: np.ndarray
    curve_m: np.ndarray
    coverage: float
    coverage_goal: float
    reachable_coverage: float
    home_coverage: float
    candidates: int
    greedy_viewpoints: int
    compute_time_s: float
    max_speed_mps: float = 1.0

    @property
    def n_viewpoints(self) -> int:
        """Viewpoints besides home."""
        return int(len(self.viewpoints) - 1)

    @property
    def time_s(self) -> float:
        """Seconds to fly the tour at `max_speed_mps` (no stops, no thinking)."""
        return self.tour_m / self.max_speed_mps

    def coverage_curve(self) -> list[tuple[float, float]]:
        """[(time_s, coverage)] along the tour at `max_speed_mps`: a step at each viewpoint reached."""
        return [(float(d) / self.max_speed_mps, float(c)) for d, c in self.curve_m]

    def to_record(self) -> dict:
        """The fields as plain JSON values (what the disk cache stores; `max_speed_mps` is the scene's)."""
        out = asdict(self)
        for name in ("viewpoints", "leg_m", "path", "curve_m"):
            out[name] = np.asarray(out[name], dtype=np.float64).tolist()
        out.pop("max_speed_mps")
        return out

    @classmethod
    def from_record(cls, record: dict, max_speed_mps: float) -> OracleTour:
        arrays = {"viewpoints": (-1, 3), "leg_m": (-1,), "path": (-1, 3), "curve_m": (-1, 2)}
        fields = dict(record)
        for name, shape in arrays.items():
            fields[name] = np.asarray(fields[name], dtype=np.float64).reshape(shape)
        fields["path"] = fields["path"].astype(np.float32)
        return cls(max_speed_mps=float(max_speed_mps), **fields)


def coverage_target(truth: GroundTruth) -> np.ndarray:
    """(nx, ny, nz) bool: the voxels coverage is counted over, as `explorer.mission.scoring` counts
    them (feasible, and more than half a voxel from every wall). Kept here so that the oracle needs
    nothing of the mission package."""
    return truth.feasible & truth.interior


def oracle_key(scene: Scene, resolution_m: float, params: OracleParams) -> str:
    """The cache key: the scene's ground-truth key, its sensor and the parameters."""
    h = hashlib.blake2b(digest_size=16)
    h.update(scene_key(scene, resolution_m).encode())
    h.update(repr(scene.sensor).encode())
    h.update(repr(params).encode())
    return h.hexdigest()


def compute_oracle(scene: Scene, params: OracleParams | None = None, truth: GroundTruth | None = None,
                   resolution_m: float = 0.2, disk_cache: bool = True) -> OracleTour | None:
    """The oracle's tour of `scene` (see the module docstring), or None when there is none: no
    feasible space, or home sees all of the goal by itself (a tour of 0 m has no ratio).
    `truth` defaults to `compute_ground_truth(scene, resolution_m)`; cached per scene content,
    sensor, parameters and code (memory, and disk unless `disk_cache` is False)."""
    params = params or OracleParams()
    if truth is not None:
        resolution_m = truth.resolution_m
    key = oracle_key(scene, resolution_m, params)
    speed = float(scene.robot.max_speed_mps)
    if key in _MEMORY:
        return _with_speed(_MEMORY[key], speed)
    record = cache.load(key) if disk_cache else None
    if record is None:
        truth = truth if truth is not None else compute_ground_truth(scene, resolution_m)
        found = _compute(scene, truth, params)
        record = {"none": True} if found is None else found.to_record()
        if disk_cache:
            cache.store(key, record)
    tour = None if record.get("none") else OracleTour.from_record(record, speed)
    if tour is not None:
        if len(_MEMORY) >= _MEMORY_SIZE:
            _MEMORY.pop(next(iter(_MEMORY)))
        _MEMORY[key] = tour
    return tour


def remember_oracle(scene: Scene, record: dict, resolution_m: float = 0.2, params: OracleParams | None = None
                    ) -> None:
    """Keep a tour computed elsewhere (`OracleTour.to_record()`, or `{"none": True}`) in this process's
    memory, so that `compute_oracle(scene)` finds it: a sweep's worker gets each scene's tour with its
    missions instead of computing it again."""
    key = oracle_key(scene, resolution_m, params or OracleParams())
    if record.get("none"):
        return
    if len(_MEMORY) >= _MEMORY_SIZE:
        _MEMORY.pop(next(iter(_MEMORY)))
    _MEMORY[key] = OracleTour.from_record(record, float(scene.robot.max_speed_mps))


def _with_speed(tour: OracleTour, speed: float) -> OracleTour:
    if tour.max_speed_mps == speed:
        return tour
    return OracleTour.from_record(tour.to_record(), speed)


def _compute(scene: Scene, truth: GroundTruth, params: OracleParams) -> OracleTour | None:
    """The oracle from scratch (uncached)."""
    t0 = time.perf_counter()
    target = coverage_target(truth)
    home_voxel = nearest_feasible_centre(truth, scene.start)
    cand = candidate_voxels(truth, params.viewpoint_spacing_m)
    if home_voxel is None or not target.any() or len(cand) == 0:
        log.info("oracle of %s: no feasible space around home, no tour", scene.name)
        return None
    voxels = np.vstack([home_voxel[None], cand])
    points = voxel_centres(truth, voxels)
    points[0] = scene.start  # home's scan is taken where the drone starts
    vis = Visibility(scene, target, truth.origin, truth.resolution_m)
    sets = visibility_sets(vis, points)
    t_seen = time.perf_counter()
    goal = goal_count(sets, params.coverage_goal)
    n_target = sets.n_targets
    home_seen = len(sets.seen(0))
    if home_seen >= goal:
        log.info("oracle of %s: home sees the goal by itself, no tour", scene.name)
        return None
    chosen = greedy_cover(sets, goal, already=(0,))
    search = TourSearch(sets, vis, build_travel_graph(truth, params.travel_coarsen), points, voxels)
    refine = RefineParams(rounds=params.refine_rounds, max_tries=params.refine_tries,
                          min_gain_m=params.refine_min_gain_m)
    tours = [improve_tour(search, start, goal, refine)  # two constructions, the shorter kept
             for start in ([0, *chosen], insertion_cover(search, goal, params.insertion_floor_m))]
    log.debug("oracle of %s: tours of %s m", scene.name, [round(search.length(t), 1) for t in tours])
    order = search.reorder(min(tours, key=search.length), params.tour_time_limit_s)
    points = np.asarray(search.points)
    path, legs = _tour_geometry(truth, search, order, points)
    curve_m = _curve(search.seen, n_target, order, legs)
    reverse = [order[0], *order[:0:-1]]  # the same closed tour flown the other way round
    backward = _curve(search.seen, n_target, reverse, legs[::-1])
    if _area(backward) > _area(curve_m) + 1e-12:  # fly it the way that sees more sooner
        order, legs, path, curve_m = reverse, legs[::-1].copy(), path[::-1].copy(), backward
    counts = CoverCounts(n_target, [search.seen[v] for v in order])
    elapsed = time.perf_counter() - t0
    log.info("oracle of %s: %d candidates seen in %.1f s, %d viewpoints (greedy %d), tour %.1f m, %.1f s in all",
             scene.name, len(cand), t_seen - t0, len(order) - 1, len(chosen), float(legs.sum()), elapsed)
    return OracleTour(
        tour_m=float(legs.sum()), viewpoints=points[order], leg_m=legs, path=path.astype(np.float32),
        curve_m=curve_m, coverage=counts.covered / n_target, coverage_goal=params.coverage_goal,
        reachable_coverage=float(np.count_nonzero(sets.union())) / n_target, home_coverage=home_seen / n_target,
        candidates=len(cand), greedy_viewpoints=len(chosen), compute_time_s=elapsed)


def _tour_geometry(truth: GroundTruth, search: TourSearch, order: list[int], points: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The closed tour's polyline (m, 3) and its legs' lengths (k + 1,): each leg the travel graph's
    shortest path from one viewpoint to the next, pulled straight."""
    graph = search.graph
    closed = [*order, order[0]]
    pieces, legs = [points[closed[0]][None]], []
    for a, b in zip(closed[:-1], closed[1:], strict=True):
        (cells,) = graph.paths(search.nodes[a], np.array([search.nodes[b]]))
        raw = np.vstack([points[a][None], graph.cell_centres(cells[1:-1]), points[b][None]])
        leg = shortcut_path(truth, raw)
        legs.append(polyline_length(leg))
        pieces.append(leg[1:])
    return np.vstack(pieces), np.asarray(legs, dtype=np.float64)


def _curve(seen_by: list[np.ndarray], n_targets: int, order: list[int], legs: np.ndarray) -> np.ndarray:
    """(k + 2, 2) [metres flown, coverage] at home, at each viewpoint of `order` and back home."""
    seen = np.zeros(n_targets, dtype=bool)
    distance, rows = 0.0, []
    for i, v in enumerate(order):
        seen[seen_by[v]] = True
        rows.append((distance, np.count_nonzero(seen) / n_targets))
        distance += float(legs[i])
    rows.append((distance, rows[-1][1]))
    return np.asarray(rows, dtype=np.float64)


def _area(curve: np.ndarray) -> float:
    """Area under the step curve [metres, coverage] (coverage holds until the next step)."""
    return float(np.sum(np.diff(curve[:, 0]) * curve[:-1, 1]))
