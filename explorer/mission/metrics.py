"""Per-mission measurements: Table I's columns of the paper and more.

Times are simulated seconds unless the name says `wall`. Volumes are m3 of the drone's own map;
`coverage` and `entered_hazard` are scored against ground truth, which the drone never reads.
`coverage` is the share of the feasible free space (the voxels a perfect map at the same resolution
marks free: see `explorer.mission.scoring.coverage_target`) that the drone's map marks free.
`path_over_oracle` and `time_over_oracle` compare the mission with the full-knowledge oracle's tour
(`explorer.oracle`, docs/oracle.md): flown path over the tour's length, exploration time over the
tour's time at max speed; None when the scene has no oracle tour, or while the mission is not over.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

TABLE_COLUMNS = (
    ("frontier_time_s", "Frontier (s)"),
    ("planning_time_s", "MP (s)"),
    ("execution_time_s", "Execution (s)"),
    ("regions_explored", "Explored"),
    ("regions_infeasible", "Infeasible"),
    ("regions_discovered", "Discovered"),
    ("volume_free_m3", "Free (m3)"),
    ("volume_occupied_m3", "Occupied (m3)"),
    ("volume_total_m3", "Total (m3)"),
    ("exploration_time_s", "Exploration time (s)"),
    ("coverage", "Coverage"),
    ("planner_calls", "Planner calls"),
    ("returned_home", "Home"),
    ("path_over_oracle", "Path / oracle"),
    ("time_over_oracle", "Time / oracle"),
)
RATIO_COLUMNS = ("coverage", "path_over_oracle", "time_over_oracle")  # shown with two decimals
EARLY_COVERAGE = 0.95  # an `explored` end below this coverage (or with reachable frontier left) is early


@dataclass
class Metrics:
    """What one mission measured. `coverage_curve`: [(time_s, coverage)] sampled as it flew.
    `sweeps`: flights to frontiers the strategy left (explorer/mission/completion.py);
    `frontier_left_voxels` / `frontier_left`: the frontier of the drone's map at the end, in all and by
    why it was not taken (voxels per fate: small, unresolvable, no_fly, out_of_reach, not_planned, goal);
    `frontier_reachable_left`: of those, the voxels that border unseen feasible space by ground truth,
    per fate (scoring only: which judgement of the drone passed over real frontier).
    `coverage_at_turn` / `frontier_reachable_at_turn`: the coverage, and the frontier voxels that border
    unseen feasible space (`scoring.reachable_frontier_count`), when exploring ended and the drone
    turned home (what the way home saw is not in them); scored by ground truth, never read by the drone."""

    scene: str = ""
    strategy: str = ""
    preset: str | None = None
    budget_s: float | None = None
    seed: int = 0
    frontier_time_s: float = 0.0
    reasoning_time_s: float = 0.0
    planning_time_s: float = 0.0
    execution_time_s: float = 0.0
    hover_time_s: float = 0.0
    regions_explored: int = 0
    regions_infeasible: int = 0
    regions_discovered: int = 0
    volume_free_m3: float = 0.0
    volume_occupied_m3: float = 0.0
    volume_total_m3: float = 0.0
    exploration_time_s: float = 0.0
    coverage: float = 0.0
    t90_s: float | None = None
    path_length_m: float = 0.0
    planner_calls: int = 0
    scans: int = 0
    returned_home: bool = False
    battery_left_s: float = 0.0
    entered_hazard: bool = False
    regions_explored_twice: int = 0
    end_reason: str = ""
    wall_time_s: float = 0.0
    sweeps: int = 0
    frontier_left_voxels: int = 0
    frontier_left: dict[str, int] = field(default_factory=dict)
    frontier_reachable_left: dict[str, int] = field(default_factory=dict)
    coverage_curve: list[tuple[float, float]] = field(default_factory=list)
    path_over_oracle: float | None = None
    time_over_oracle: float | None = None
    coverage_at_turn: float | None = None
    frontier_reachable_at_turn: int | None = None

    @property
    def explored_early(self) -> bool:
        """Ended `explored` although, when it turned home, coverage was under `EARLY_COVERAGE` or
        frontier was left that borders unseen feasible space (scored at the turn, so that a frontier the
        way home uncovered is not held against the decision)."""
        if not self.end_reason.startswith("explored"):
            return False
        cov = self.coverage if self.coverage_at_turn is None else self.coverage_at_turn
        return cov < EARLY_COVERAGE or (self.frontier_reachable_at_turn or 0) > 0

    @property
    def thinking_share(self) -> float:
        """Frontier + reasoning + planning time over the mission's simulated time."""
        if self.exploration_time_s <= 0:
            return 0.0
        return (self.frontier_time_s + self.reasoning_time_s + self.planning_time_s) / self.exploration_time_s

    @property
    def speedup_vs_real_time(self) -> float:
        return self.exploration_time_s / self.wall_time_s if self.wall_time_s > 0 else 0.0

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["coverage_curve"] = [[float(t), float(c)] for t, c in self.coverage_curve]
        out["thinking_share"] = self.thinking_share
        out["explored_early"] = self.explored_early
        out["speedup_vs_real_time"] = self.speedup_vs_real_time
        return out


def time_to_coverage(curve: list[tuple[float, float]], level: float) -> float | None:
    """The first time the coverage curve reached `level` (0..1), or None if it never did."""
    for t, c in curve:
        if c >= level:
            return float(t)
    return None


def table_row(m: Metrics, label: str) -> str:
    """One Markdown row of Table I for `m`, labelled `label`."""
    cells = [label]
    for key, _ in TABLE_COLUMNS:
        value = getattr(m, key)
        if value is None:
            cells.append("-")
        elif isinstance(value, bool):
            cells.append("yes" if value else "NO")
        elif isinstance(value, float):
            cells.append(f"{value:.2f}" if key in RATIO_COLUMNS else f"{value:.0f}")
        else:
            cells.append(str(value))
    return "| " + " | ".join(cells) + " |"


def table_header(first: str = "Problem") -> str:
    names = [first] + [title for _, title in TABLE_COLUMNS]
    return "| " + " | ".join(names) + " |\n|" + "---|" * len(names)
