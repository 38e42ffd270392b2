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

from explorer.common.clock import compute_time
from explorer.common.events import DecisionEvent, Event, StatusEvent
from explorer.common.results import NavResult
from explorer.mapping import FrontierCluster
from explorer.mission.context import MissionContext, MissionStop
from explorer.mission.explore import (
    MAX_BATTERY_REFUSALS,
    ProgressWatch,
    note_failure,
    note_unaffordable,
    note_visit,
    usable_clusters,
)
from explorer.mission.high_level import initial_scans
from explorer.mission.knowledge_sync import update_regions
from explorer.planning import GeodesicField, NavGoal, cluster_target, navigate

Ranker = Callable[[MissionContext, list[FrontierCluster]], list[tuple[FrontierCluster, float]]]


def largest_first(ctx: MissionContext, clusters: list[FrontierCluster]) -> list[tuple[FrontierCluster, float]]:
    return sorted(((c, float(c.size)) for c in clusters), key=lambda cs: -cs[1])


def nearest_by_path(ctx: MissionContext, clusters: list[FrontierCluster]) -> list[tuple[FrontierCluster, float]]:
    field = GeodesicField(ctx.planner.validity, ctx.drone.position, coarsen=2, snap_radius_m=1.5)
    targets = np.stack([cluster_target(c, ctx.vmap) for c in clusters])
    dist = field.distance_at(targets)
    ranked = [(c, float(d)) for c, d in zip(clusters, dist, strict=True) if np.isfinite(d)]
    return sorted(ranked, key=lambda cd: cd[1])


def frontier_loop(ctx: MissionContext, rank: Ranker, label: str) -> Generator[Event, None, str]:
    """Go to the best-ranked frontier cluster; on PathNotFound exclude it and try the next."""
    yield from initial_scans(ctx)
    watch = ProgressWatch.for_mission(ctx)
    while True:
        ctx.checkpoint()
        ctx.phase = "exploring"
        t0 = compute_time()
        clusters = usable_clusters(ctx, ctx.frontiers.clusters)
        ranked = rank(ctx, clusters) if clusters else []
        elapsed = compute_time() - t0
        ctx.reasoning_time_s += elapsed
        ctx.think(elapsed)
        yield DecisionEvent(ctx.clock.time_s, formula=label, chosen=str(ranked[0][0].id) if ranked else None,
                            explanation={"formula": label, "candidates": [
                                {"cluster": int(c.id), "score": s, "centroid": np.asarray(c.centroid).tolist()}
                                for c, s in ranked[:10]]})
        if not ranked:
            return "explored"
        moved = False
        refused = 0
        for cluster, _ in ranked:
            ctx.checkpoint()
            outcome = yield from navigate(ctx.nav, NavGoal(region_type=None, clusters=[cluster]))
            if outcome.result is NavResult.EXECUTED:
                moved = True
                note_visit(ctx, outcome)
                watch.observe()
                break
            if outcome.result is NavResult.PATH_NOT_FOUND:
                note_failure(ctx, outcome, [cluster])  # as in Explore: a goal failing twice is banned
                continue
            if outcome.result is NavResult.ABORTED:
                ctx.checkpoint()
                raise MissionStop("abort")
            # BatteryLimit: set this frontier aside and try the next one, as `semantic` does.
            refused += 1
            if refused >= MAX_BATTERY_REFUSALS or not note_unaffordable(ctx, outcome):
                return "budget"
        if watch.stalled:  # the same diminishing-returns test as `semantic`'s RegionExplored
            return "explored"
        if not moved:
            yield StatusEvent(ctx.clock.time_s, phase="exploring", message="no frontier reachable now")
        # Regions do not decide anything here; they are tracked, free of charge, so that the console and
        # the metrics can show what was explored exactly as for `semantic`.
        yield from update_regions(ctx, charge=False)


def frontier_strategy(ctx: MissionContext) -> Generator[Event, None, str]:
    return (yield from frontier_loop(ctx, largest_first, "largest_frontier"))


def nearest_strategy(ctx: MissionContext) -> Generator[Event, None, str]:
    return (yield from frontier_loop(ctx, nearest_by_path, "nearest_frontier"))
