"""The exploration mission (paper Algorithms 2 and 3), its strategies and metrics.

Public API: Mission, MissionConfig, MissionState, Metrics and STRATEGIES. The events a mission yields
are in `explorer.common.events`.
"""

from explorer.mission.config import STRATEGIES, MissionConfig
from explorer.mission.metrics import Metrics
from explorer.mission.mission import Mission, MissionState

__all__ = ["STRATEGIES", "Metrics", "Mission", "MissionConfig", "MissionState"]
