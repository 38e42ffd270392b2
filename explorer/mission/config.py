"""Mission parameters: what a user chooses for one mission. They travel with the mission request,
never in globals."""

from __future__ import annotations

from dataclasses import dataclass

from explorer.errors import UnknownNameError, UserError

STRATEGIES = ("semantic", "frontier", "nearest")


@dataclass(frozen=True)
class MissionConfig:
    """One mission's choices.

    strategy:     "semantic" (the paper's App1), "frontier" (App2) or "nearest" (Yamauchi).
    budget_s:     flight-time limit in seconds (the paper's Problems 2-4); None = the battery only.
    seed:         seeds the sensor noise and the planner, so a seed gives the same mission.
    planner:      an OMPL geometric planner by name.
    think_time_s: None = the clock advances by the measured compute time of each decision (the
                  paper counts thinking in its exploration time); a number = that fixed time per
                  decision (deterministic mode, for tests).
    reserve_s:    battery kept back on top of the estimated way home.
    max_steps:    a hard cap on decisions so a mission always ends.
    """

    strategy: str = "semantic"
    budget_s: float | None = None
    seed: int = 0
    planner: str = "RRTConnect"
    think_time_s: float | None = None
    planning_time_limit_s: float = 0.5
    reserve_s: float = 20.0
    max_steps: int = 400

    def __post_init__(self) -> None:
        if self.strategy not in STRATEGIES:
            raise UnknownNameError("strategy", self.strategy, list(STRATEGIES))
        if self.budget_s is not None and not self.budget_s > 0:
            raise UserError(f"budget_s: expected a positive number of seconds or none, got {self.budget_s!r}")
        if self.think_time_s is not None and self.think_time_s < 0:
            raise UserError(f"think_time_s: expected >= 0, got {self.think_time_s!r}")
        if self.reserve_s < 0:
            raise UserError(f"reserve_s: expected >= 0, got {self.reserve_s!r}")
