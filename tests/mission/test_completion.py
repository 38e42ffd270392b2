"""Completion grounded in the map: a mission ends `explored` only when no frontier is left that the
drone could reach and see, whatever its strategy did; every frontier left is accounted for."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from explorer.common.results import EndReason
from explorer.common.scan import HazardObservation
from explorer.mission import Mission, MissionConfig
from explorer.mission import strategies as strategies_module
from explorer.mission.completion import FrontierFate, classify_frontier
from explorer.mission.high_level import initial_scans
from explorer.scene import load_scene


def _started(scene_name: str) -> Mission:
    """A mission after its first scans at the start."""
    mission = Mission(load_scene(scene_name), MissionConfig(think_time_s=0.05))
    list(initial_scans(mission.world, mission.robot))
    return mission


def test_every_frontier_voxel_has_a_fate_and_the_tunnel_ahead_is_a_goal():
    mission = _started("corridor")
    report = classify_frontier(mission.world, mission.memory, mission.robot, mission.config.policy)
    assert report.total_voxels == sum(c.size for c in mission.world.frontiers.clusters) > 0
    assert report.goals and report.voxels[FrontierFate.GOAL] > 0
    assert [d for _, d in report.goals] == sorted(d for _, d in report.goals)  # nearest first


def test_a_frontier_inside_a_no_fly_zone_is_no_goal():
    mission = _started("corridor")
    policy = mission.config.policy
    goal, _ = classify_frontier(mission.world, mission.memory, mission.robot, policy).goals[0]
    at = np.asarray(goal.centroid, dtype=np.float64)
    mission.world.hazards.add([HazardObservation("gas", "flammable", at, points=at[None].astype(np.float32))])
    report = classify_frontier(mission.world, mission.memory, mission.robot, policy)
    assert goal.id not in {c.id for c, _ in report.goals}
    assert report.voxels[FrontierFate.NO_FLY] >= goal.size


def _give_up_at_once(world, memory, robot, policy, reasoner):
    """A strategy that scans at the start and declares the space explored."""
    yield from initial_scans(world, robot)
    return EndReason.EXPLORED


@pytest.mark.slow
def test_a_strategy_that_gives_up_at_once_still_ends_with_the_space_seen(monkeypatch):
    lazy = dataclasses.replace(strategies_module.STRATEGY_REGISTRY["nearest"], explore=_give_up_at_once)
    monkeypatch.setitem(strategies_module.STRATEGY_REGISTRY, "nearest", lazy)
    mission = Mission(load_scene("tjunction"), MissionConfig(strategy="nearest", think_time_s=0.05))
    events = list(mission.run())
    metrics = mission.metrics()
    assert metrics.end_reason == "explored" and metrics.returned_home
    assert metrics.sweeps >= 1 and metrics.coverage > 0.95
    sweeps = [e for e in events if e.kind == "decision" and e.formula == "sweep"]
    assert sweeps and "can reach and see" in sweeps[0].explanation["sentence"]
    assert set(metrics.frontier_left) <= {f.value for f in FrontierFate}
    assert metrics.frontier_left_voxels == sum(metrics.frontier_left.values())
