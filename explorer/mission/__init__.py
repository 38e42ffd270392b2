"""The exploration mission (paper Algorithms 2 and 3), its strategies, metrics and benchmark.

Public API: Mission, MissionConfig, MissionState, Metrics, STRATEGIES and the event types
(`explorer.mission.events`). `Mission` is imported lazily: the planning layer imports the event types
from this package, and the mission imports the planning layer.
"""

from typing import Any

from explorer.mission.config import STRATEGIES, MissionConfig
from explorer.mission.metrics import Metrics

__all__ = ["STRATEGIES", "Metrics", "Mission", "MissionConfig", "MissionState"]


def __getattr__(name: str) -> Any:
    if name in ("Mission", "MissionState"):
        from explorer.mission import mission

        return getattr(mission, name)
    raise AttributeError(f"module 'explorer.mission' has no attribute {name!r}")
