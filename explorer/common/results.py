"""The results the layers hand each other, as enums: what Navigate (Algorithm 1) and Explore
(Algorithm 2) came to. The paper's Res values are these, with its names."""

from __future__ import annotations

from enum import Enum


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
