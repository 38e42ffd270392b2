"""The baselines, built as well as we can and sharing every part with `semantic` that the paper does
not switch off (sensor, map, frontier tracker, planner, battery check, hazard no-fly zones):

- `frontier`: the paper's App2. EvalRgn, SetGoal and NextBestRgn are off: frontier clusters over the
  whole map go straight to the motion planner, largest first, the next one when a plan fails.
- `nearest`: classic frontier exploration (Yamauchi 1997): the cluster nearest by path length through
  known free space.
"""

from __future__ import annotations

from collections.abc import Callable, Generator

import numpy as np

from explorer.common.clock import ComputeKind, compute_time
from explorer.common.events import DecisionEvent, Event, StatusEvent
from explorer.common.results import EndReason, NavResult, Phase
from explorer.mapping import FrontierCluster
from explorer.mission.frontier_goals import note_failure, note_unaffordable, usable_clusters
from explorer.mission.high_level import initial_scans
from explorer.mission.memory import ExplorationMemory
from explorer.mission.network import update_regions
from explorer.mission.policy import KnowledgeParams, MissionPolicy
from explorer.mission.progress import FlightGain
from explorer.planning import GeodesicField, NavGoal, Robot, cluster_target, navigate
from explorer.world import WorldModel

Ranker = Callable[[WorldModel, Robot, list[FrontierCluster], KnowledgeParams], list[tuple[FrontierCluster, float]]]


def largest_first(world: WorldModel, robot: Robot, clusters: list[FrontierCluster],
                  params: KnowledgeParams) -> list[tuple[FrontierCluster, float]]:
    return sorted(((c, float(c.size)) for c in clusters), key=lambda cs: -cs[1])


def nearest_by_path(world: WorldModel, robot: Robot, clusters: list[FrontierCluster],
                    params: KnowledgeParams) -> list[tuple[FrontierCluster, float]]:
    field = GeodesicField(robot.planner.validity, robot.drone.position, coarsen=params.cost_field_coarsen,
                          snap_radius_m=params.cost_field_snap_m)
    targets = np.stack([cluster_target(c, world.vmap) for c in clusters])
    dist = field.distance_at(targets)
    ranked = [(c, float(d)) for c, d in zip(clusters, dist, strict=True) if np.isfinite(d)]
    return sorted(ranked, key=lambda cd: cd[1])


def frontier_loop(world: WorldModel, memory: ExplorationMemory, robot: Robot, policy: MissionPolicy, rank: Ranker,
                  label: str) -> Generator[Event, None, EndReason]:
    """Go to the best-ranked frontier cluster; on PathNotFound exclude it and try the next."""
    yield from initial_scans(world, robot)
    yield StatusEvent(robot.clock.time_s, phase=Phase.EXPLORING, message=f"exploring by {label.replace('_', ' ')}")
    sensor = robot.sensor.spec
    while True:
        robot.commands.checkpoint()
        t0 = compute_time()
        clusters = usable_clusters(world, memory, world.frontiers.clusters, policy.frontiers, sensor)
        ranked = rank(world, robot, clusters, policy.knowledge) if clusters else []
        robot.think(ComputeKind.REASONING, compute_time() - t0)
        yield DecisionEvent(robot.clock.time_s, formula=label, chosen=str(ranked[0][0].id) if ranked else None,
                            explanation={"formula": label, "candidates": [
                                {"cluster": int(c.id), "score": s, "centroid": np.asarray(c.centroid).tolist()}
                                for c, s in ranked[:10]]})
        if not ranked:
            return EndReason.EXPLORED
        moved = False
        refused = 0
        for cluster, _ in ranked:
            robot.commands.checkpoint()
            gain = FlightGain(world, robot.clock)
            outcome = yield from navigate(world, robot, NavGoal(region_type=None, clusters=[cluster]))
            if outcome.result is NavResult.EXECUTED:
                moved = True
                memory.goals.note_visit(outcome, stale=gain.stale(policy.explore))
                break
            if outcome.result is NavResult.PATH_NOT_FOUND:
                note_failure(world, memory, outcome, [cluster])  # as in Explore: a goal failing twice is banned
                continue
            if outcome.result is NavResult.ABORTED:
                robot.commands.abort_now()
            # BatteryLimit: set this frontier aside and try the next one, as `semantic` does.
            refused += 1
            if refused >= policy.explore.max_battery_refusals or not note_unaffordable(memory, outcome):
                return EndReason.BUDGET
        if not moved:
            yield StatusEvent(robot.clock.time_s, phase=Phase.EXPLORING, message="no frontier reachable now")
        # Regions do not decide anything here; they are tracked, free of charge, so that the console and
        # the metrics can show what was explored exactly as for `semantic`.
        yield from update_regions(world, memory, robot, policy.knowledge, charge=False)


def frontier_strategy(world: WorldModel, memory: ExplorationMemory, robot: Robot,
                      policy: MissionPolicy) -> Generator[Event, None, EndReason]:
    return (yield from frontier_loop(world, memory, robot, policy, largest_first, "largest_frontier"))


def nearest_strategy(world: WorldModel, memory: ExplorationMemory, robot: Robot,
                     policy: MissionPolicy) -> Generator[Event, None, EndReason]:
    return (yield from frontier_loop(world, memory, robot, policy, nearest_by_path, "nearest_frontier"))
