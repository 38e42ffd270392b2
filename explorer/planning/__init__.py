"""Navigation (paper section V, Algorithm 1): OMPL motion planning on the occupancy map, SetGoal by
region type, CheckPower with the way home through known free space, and Navigate with re-planning.
`Robot` is the drone as a mission flies it (body, sensors, clock, planner, Navigate's bookkeeping)."""

from explorer.planning.affordable import AffordablePart
from explorer.planning.flight import expand_map, move_to_conf
from explorer.planning.geodesic import GeodesicField, cost_matrix, path_costs
from explorer.planning.goal_selection import Goal, cluster_target, region_type_name, set_goal
from explorer.planning.motion_planner import (
    PLANNERS,
    MotionPlanner,
    MPQuery,
    PlanResult,
    PlanStatus,
    planner_class,
    set_mp_query,
)
from explorer.planning.navigate import NavGoal, NavOutcome, navigate
from explorer.planning.no_fly import HazardAwareValidity
from explorer.planning.params import NavParams
from explorer.planning.power import PowerEstimate, check_power, estimate_power
from explorer.planning.robot import NavLog, NavStats, Robot
from explorer.planning.validity import ValidityChecker, ValiditySnapshot, densify, path_length

__all__ = [
    "PLANNERS", "AffordablePart", "GeodesicField", "Goal", "HazardAwareValidity", "MPQuery", "MotionPlanner",
    "NavGoal", "NavLog", "NavOutcome", "NavParams", "NavStats", "PlanResult", "PlanStatus", "PowerEstimate",
    "Robot", "ValidityChecker", "ValiditySnapshot", "check_power", "cluster_target", "cost_matrix", "densify",
    "estimate_power", "expand_map", "move_to_conf", "navigate", "path_costs", "path_length", "planner_class",
    "region_type_name", "set_goal", "set_mp_query",
]
