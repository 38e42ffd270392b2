"""The mission's tuned numbers, one frozen dataclass per policy, each field with its unit and the
measurement that chose it (docs/parameters.md lists them all). A mission carries them in its
`MissionConfig.policy`; nothing reads a module constant instead."""

from __future__ import annotations

import dataclasses
import inspect
import math
from dataclasses import dataclass, field
from typing import Any

from explorer.knowledge import TourParams
from explorer.mapping import OccupancyParams
from explorer.planning import NavParams
from explorer.regions import RegionParams
from explorer.world import WorldParams


@dataclass(frozen=True)
class ExploreParams:
    """How hard Explore (Algorithm 2) and a mission try.

    max_goals_per_region: flights one Explore may ask for.
    max_battery_refusals: CheckPower refusals in one Explore (or one decision loop) before the budget
        is over: a nearer goal may still be affordable after one refusal, rarely after three.
    min_gain_m3, min_rate_m3_s: a flight is stale when the unknown space it turned into known (free or
        occupied) space is less than min_gain_m3, or less than min_rate_m3_s per second it took. A
        flight into a real opening turns tens to hundreds of m3 into known space (about 4 m3/s on
        average over a whole mine mission); a stale one went to a frontier the sensor cannot resolve
        from where the drone can fly (voxels straddling a rough wall, blind cones, range-noise specks),
        and the goal it flew to is no goal again. Explore runs until its region has no usable frontier
        left, and a mission until its map has none (explorer/mission/completion.py).
    max_steps, steps_per_endurance_min: a hard cap on a mission's steps (decisions and flights), so that
        any mission ends: max_steps, or steps_per_endurance_min per minute of the drone's endurance when
        that is more. A fixed 400 stopped nearest-frontier at 0.83-0.85 coverage on both large mines of
        the corpus's report split (1 km of tunnels, a step per short flight: 400 steps in 1,455 s, one
        every 3.6 s); 30 a minute is a step every 2 s of battery.
    """

    max_goals_per_region: int = 40
    max_battery_refusals: int = 3
    min_gain_m3: float = 0.5
    min_rate_m3_s: float = 0.5
    max_steps: int = 400
    steps_per_endurance_min: float = 30.0

    def step_cap(self, endurance_s: float) -> int:
        """The most steps a mission with `endurance_s` seconds of battery may take."""
        return max(self.max_steps, math.ceil(self.steps_per_endurance_min * endurance_s / 60.0))


@dataclass(frozen=True)
class FrontierParams:
    """FindFrontier's filter: which frontier clusters are goals worth a flight.

    opening_min_voxels: a frontier patch of at least this many voxels (about 5 m2 at 0.2 m, half a
        tunnel's cross-section) is an opening, not a leftover: when the flights around the drone stopped
        paying, Explore goes on with such patches only, once (a chamber's far side held 5 % of the mine).
    speck_max_voxels: any patch this small (0.16 m2 at 0.2 m) is a speck between wall returns.
    pocket_max_voxels, pocket_min_vertical: a small patch facing straight up or down (|direction z| at
        least this) is a pocket of floor or ceiling the camera's vertical field of view has not covered
        yet (right under a hover point); it is seen as soon as the drone flies on, or it is rock. On the
        tune split (5 small mines x 2 seeds x semantic and tour) 92 of 599 frontier goals were such
        patches of 41-80 voxels: they took 820 of the 5,072 m flown, and 2 of them bordered unknown space
        the drone could fly (ground truth, scoring only). 80 instead of 40, with the open-view rule
        (resolving_rays), side by side on the same missions: semantic's path in all 10 % shorter (8 of
        10 shorter), tour's 13 % (9 of 10), coverage unchanged.
    seen_close_m: a frontier the camera had in its field of view from closer than this and that is still
        a frontier is one the sensor cannot resolve from the flyable space around it (a voxel at a
        grazing angle, a gap behind a ledge): at 1 degree a ray every 3.5 cm at 2 m resolves any 0.2 m
        voxel in open view. Flights to such patches gained 0.1-1.2 m3 each in problem-4 traces, while
        every frontier worth a flight (20-140 m3) had been seen from 2.3 m or farther.
    small_seen_close_m: a patch smaller than an opening is a leftover already when seen from within this:
        in budget-120 traces, flights to 21-62 voxel patches seen from 2.0-2.5 m gained 0.1-0.8 m3 each
        for 3-20 s of flight (a branch's SetGoal sends the drone to the farthest one).
    resolving_rays: a frontier the camera had in open view (inside its field of view, nothing but known
        free space between) from where its rays fell at least this many across a map voxel (5.7 m at
        1 degree and 0.2 m) and that is still a frontier is one no flight resolves (`seen_in_open_view`):
        the rays that reached it ended there. On the tune split (5 small mines x 2 seeds x semantic and
        tour), 30 of 599 frontier flights went to such patches; by ground truth (scoring only) none of
        them bordered unknown space the drone could fly, and they took 302 m of the 5,072 m flown for
        51 m3. Every flight that did border such space (250) was to a patch no place within 7 m had in
        open view.
    hazard_clearance_m: a patch whose centroid lies within the no-fly margin plus this of a sensed
        hazard is no goal.
    banned_goal_radius_m: two goals this close are the same goal (a goal tried twice is banned).
    """

    opening_min_voxels: int = 120
    speck_max_voxels: int = 20
    pocket_max_voxels: int = 80
    pocket_min_vertical: float = 0.8
    seen_close_m: float = 2.0
    small_seen_close_m: float = 3.0
    resolving_rays: float = 2.0
    hazard_clearance_m: float = 0.5
    banned_goal_radius_m: float = 1.5


@dataclass(frozen=True)
class KnowledgeParams:
    """What the rules are given: the geometric functions and the readings.

    frontier_worth_m_per_voxel: phi2 ranks the robot's neighbours by fMinDist less what their open
        frontier is worth: 0.1 m of flight per frontier voxel (a 3 m tunnel's cross-section, ~200
        voxels, is worth 20 m: the camera sees 10 m down it and the drone need not fly there and back).
        With distance alone the drone took the east branch 0.6 m nearer before the chamber tunnel (796
        voxels against 470) and reached the chamber when the battery had to take it home. Measured,
        semantic, 5 seeds, medians, worth 0 / 0.05 / 0.1 m per voxel: problem-2 coverage 0.76 / 0.83 /
        0.83, problem-3 0.56 / 0.71 / 0.71, problem-4 0.35 / 0.35 / 0.35, problem-1 time 208 / 224 / 204 s.
    attribution_radius_m: a hazard sensed outside every region belongs to the region whose anchor point
        (entrance or centroid) is nearest within this.
    gas_reading_slack_m: a region's gas is notFlammable once the gas detector came within its range plus
        this of the region's anchors without a reading.
    sure_fraction, sure_slack_m: a region is out of the battery's reach (avoid(R, beyond_battery(Need,
        Have))) only when sure_fraction * Need - sure_slack_m > Have: the planner's paths are a little
        shorter than the grid's, and a region the drone might still afford is for CheckPower to refuse,
        with a plan whose affordable part can then be flown.
    cost_field_coarsen, cost_field_snap_m: the grid field fMinDist is read from (0.4 m cells on a 0.2 m
        map), and how far a point may be snapped onto it.
    inspections_per_region: approaches to a region whose gas or vision is unknown before it is left.
    """

    frontier_worth_m_per_voxel: float = 0.1
    attribution_radius_m: float = 3.0
    gas_reading_slack_m: float = 0.5
    sure_fraction: float = 0.85
    sure_slack_m: float = 1.0
    cost_field_coarsen: int = 2
    cost_field_snap_m: float = 1.5
    inspections_per_region: int = 2


@dataclass(frozen=True)
class MissionPolicy:
    """Every tuned number of a mission, by policy."""

    explore: ExploreParams = field(default_factory=ExploreParams)
    frontiers: FrontierParams = field(default_factory=FrontierParams)
    knowledge: KnowledgeParams = field(default_factory=KnowledgeParams)
    navigation: NavParams = field(default_factory=lambda: NavParams(reserve_s=20.0, home_coarsen=2,
                                                                    planning_time_s=0.5,
                                                                    home_reserve_fraction=0.25))
    world: WorldParams = field(default_factory=WorldParams)
    tour: TourParams = field(default_factory=TourParams)
    occupancy: OccupancyParams = field(default_factory=OccupancyParams)
    regions: RegionParams = field(default_factory=RegionParams)


def policy_markdown(policy: MissionPolicy | None = None) -> str:
    """Every tuned number of `policy` (the defaults by default) as Markdown: per policy its class's
    docstring (units, and the measurements that chose them) and a table of its fields. This is
    docs/parameters.md; `explorer params` prints it."""
    policy = policy or MissionPolicy()
    out = ["# Parameters", "",
           "Every tuned number of a mission, by policy: `MissionConfig.policy` holds them (a frozen",
           "dataclass each; `explorer.mission.policy`). Made by `explorer params`, which prints the",
           "defaults; each policy's text says what its numbers mean, their units and what chose them.", ""]
    for f in dataclasses.fields(policy):
        out += _group(f.name, getattr(policy, f.name))
    return "\n".join(out).rstrip() + "\n"


def _group(name: str, params: Any) -> list[str]:
    cls = type(params)
    lines = [f"## `{name}`: {cls.__name__}", "", "```text", inspect.cleandoc(cls.__doc__ or ""), "```", "",
             "| field | default |", "|---|---|"]
    nested = []
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if dataclasses.is_dataclass(value):
            nested.append((f"{name}.{f.name}", value))
            lines.append(f"| `{f.name}` | see `{name}.{f.name}` below |")
        else:
            lines.append(f"| `{f.name}` | `{value!r}` |")
    lines.append("")
    for sub_name, sub in nested:
        lines += _group(sub_name, sub)
    return lines
