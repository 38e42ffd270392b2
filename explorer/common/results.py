"""The results the layers hand each other, as enums: what Navigate (Algorithm 1) and Explore
(Algorithm 2) came to. The paper's Res values are these, with its names."""

from __future__ import annotations

from enum import Enum, StrEnum


class NavResult(Enum):
    """The paper's Res values of Navigate (plus ABORTED when the operator stopped the mission)."""

    EXECUTED = "executed"
    PATH_NOT_FOUND = "path_not_found"
    BATTERY_LIMIT = "battery_limit"
    ABORTED = "aborted"


class ExploreResult(Enum):
    """How Explore (Algorithm 2) left a region."""

    EXPLORED = "explored"
    BATTERY_LIMIT = "battery_limit"
    UNREACHABLE = "unreachable"  # none of its frontiers could be reached and the drone is not in it
    HAZARDOUS = "hazardous"  # the sensors found flammable gas or degraded vision in it: not marked explored


class EndReason(StrEnum):
    """Why exploration ended. A mission that did not come home says so as well (`Metrics.end_reason`
    then reads e.g. "budget_not_home")."""

    EXPLORED = "explored"  # nothing left to explore that the drone could reach and see
    BUDGET = "budget"  # the battery (or the budget) could take the drone no farther and home
    NOTHING_REACHABLE = "nothing_reachable"  # the start gave no region to explore
    ABORTED = "aborted"
    RECALLED = "recalled"
    STEP_LIMIT = "step_limit"  # the mission's hard cap on steps
    BATTERY_EMPTY = "battery_empty"  # the battery ran out in flight (a fault: CheckPower misjudged)
    FAILED = "failed"

    def label(self, returned_home: bool) -> str:
        """The end as Metrics report it: this reason, with "_not_home" when the drone is not home (an
        aborted mission stops where it is, so it never says so)."""
        return self.value if returned_home or self is EndReason.ABORTED else f"{self.value}_not_home"


class Phase(StrEnum):
    """What the mission is doing, as the console shows it."""

    STARTING = "starting"
    EXPLORING = "exploring"
    NAVIGATING = "navigating"
    INSPECTING = "inspecting"
    RETURNING = "returning"
    HOME = "home"
    STRANDED = "stranded"
    FINISHED = "finished"
    ABORTED = "aborted"
