"""Mission parameters: what a user chooses for one mission, and the policies (every tuned number)
it flies with. They travel with the mission request, never in globals."""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field

from explorer.errors import UnknownNameError, UserError
from explorer.mission.policy import MissionPolicy

STRATEGIES = ("semantic", "frontier", "nearest", "tour")
# the console's and the CLI's: it won the report split on two seeds (docs/corpus.md); semantic is Table I's
DEFAULT_STRATEGY = "tour"
MAX_SEED = 2**32 - 1  # numpy's and OMPL's seeds are unsigned 32-bit
MAX_BUDGET_S = 86_400.0


@dataclass(frozen=True)
class MissionConfig:
    """One mission's choices.

    strategy:     "tour" (the default: clingo plans the order of every candidate region, beyond the paper),
                  "semantic" (the paper's App1), "frontier" (App2) or "nearest" (Yamauchi).
    budget_s:     flight-time limit in seconds (the paper's Problems 2-4); None = the battery only.
    seed:         seeds the sensor noise and the planner, so a seed gives the same mission.
    planner:      an OMPL geometric planner by name.
    think_time_s: None = the clock advances by the measured compute time of each thought (the paper
                  counts thinking in its exploration time); a number = that fixed time per thought
                  (deterministic mode, for tests: the same seed flies the same mission under any load).
    policy:       every tuned number, by policy (explorer.mission.policy).
    """

    strategy: str = DEFAULT_STRATEGY
    budget_s: float | None = None
    seed: int = 0
    planner: str = "RRTConnect"
    think_time_s: float | None = None
    policy: MissionPolicy = field(default_factory=MissionPolicy)

    def __post_init__(self) -> None:
        if self.strategy not in STRATEGIES:
            raise UnknownNameError("strategy", self.strategy, list(STRATEGIES))
        if isinstance(self.seed, bool) or not isinstance(self.seed, numbers.Integral) or not 0 <= self.seed <= MAX_SEED:
            raise UserError(f"seed: expected an integer from 0 to {MAX_SEED}, got {self.seed!r}")
        if self.budget_s is not None and not (0 < self.budget_s <= MAX_BUDGET_S):
            raise UserError(f"budget_s: expected a number of seconds from 0 to {MAX_BUDGET_S:g} or none, "
                            f"got {self.budget_s!r}")
        if self.think_time_s is not None and not (0 <= self.think_time_s <= 60):
            raise UserError(f"think_time_s: expected 0 to 60 seconds, got {self.think_time_s!r}")
