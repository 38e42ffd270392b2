"""The exploration mission (paper Algorithms 2 and 3), its strategies and metrics.

Public API: Mission, MissionConfig, MissionState, Metrics, STRATEGIES and DEFAULT_STRATEGY. The events a mission yields
are in `explorer.common.events`.
"""

from explorer.mission.config import DEFAULT_STRATEGY, STRATEGIES, MissionConfig
from explorer.mission.metrics import Metrics
from explorer.mission.mission import Mission, MissionState

__all__ = ["DEFAULT_STRATEGY", "STRATEGIES", "Metrics", "Mission", "MissionConfig", "MissionState"]
