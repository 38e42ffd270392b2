"""Navigate's tuned numbers (Algorithm 1), with their units and the measurements that chose them."""

from __future__ import annotations

from dataclasses import dataclass, replace

from explorer.planning.power import PowerEstimate, estimate_power


@dataclass(frozen=True)
class NavParams:
    """How the drone navigates: planning, CheckPower, CheckCollision and the flight's bookkeeping.

    max_replans:        re-plans after conflicts before PATH_NOT_FOUND.
    scan_spacing_m:     metres flown between scans (None: max speed / the sensor's rate).
    reserve_s, reserve_fraction, allowance_s: what CheckPower keeps back on top of the way home
                        (seconds, a share of the battery, seconds).
    home_reserve_fraction: and a share of the way home's own flight time, which grows with it: a way
                        home crosses a map that still changes, and its re-plans and detours make it take
                        longer than its estimate (see `power.py`), where a fixed reserve covers a short
                        way home and not a long one. The mission's 0.25: on the tune split
                        (gen-medium-206, tour) a way home's first plan was 1.28x CheckPower's estimate and
                        its re-plans went round a loop, and the battery ran out on the way; 36 missions
                        of six medium mines (three of them new seeds) flown with 0, 0.1 and 0.25 (and
                        three plans home) all came home, 0.25 costing no coverage beyond the spread.
    planning_time_s:    OMPL's time limit per query (None: the planner's own, 0.5 s).
    check_power:        CheckPower on (off on the way home, which must be flown whatever it costs).
    home_coarsen:       grid coarsening of the way-home field (2: 0.4 m cells on a 0.2 m map).
    max_recovery_m:     how far a drifted start may be moved to the nearest valid state.
    display_points:     returns per scan kept in the ScanEvent, for display only.
    frontiers_event_period_s: simulated seconds between two FrontiersEvents while flying (the frontier
                        tracker is lazy: reading its clusters for the event is what costs; 0 = every scan).
    frontiers_event_min_wall_s: and at least this much wall-clock time between two while flying, unless
                        the think time is fixed (deterministic runs keep their event stream): a console
                        shows two updates a second, while a mission simulated at 20x real time would read
                        the clusters 20 times a second for it (at 0.25 s, 63 reads cost 0.7 s of a 14.6 s
                        problem-1 mission). The frontiers at the end of each flight always go out.
    stop_short_m:       a conflict this close to the goal (the map filled in around a frontier viewpoint)
                        ends the flight where the path is still valid instead of re-planning: the camera
                        sees 10 m, a metre short of the viewpoint sees the same frontier, and the re-plan
                        would cost a planner call (5 of 14 re-plans in a problem-1 mission). Not on the
                        way home (CheckPower off): home is where the drone must end.
    part_step_m, min_part_m, part_margin_s: the part of a refused flight that the battery still affords
                        (see AffordablePart) is sampled every part_step_m metres, is worth flying from
                        min_part_m, and keeps part_margin_s seconds back because the flight there is
                        planned anew (its path may be a little longer than that stretch of the refused one).
    grid_stretch, grid_slack_m: how much longer than a path the way-home field's grid distance between two
                        of its points can be (26-neighbour steps: at most ~8 % off a straight line, plus the
                        cells the points are read in), for the refusal bound: generous, so that a part that
                        could win is always planned.
    round_factor, round_slack_m: a plan longer than round_factor times the valid voxels' way plus
                        round_slack_m went round a loop, and is asked again once (mine-loops seed 1: 41 m
                        flown to a goal 6.9 m away by the valid voxels).
    homeward_planning_time_s: OMPL's time limit on the way home, where a failure strands the drone.
    plan_tries, homeward_plan_tries: plans asked per (re-)plan, the shortest kept; on the way home more
                        than one: RRT-Connect returns the first path its trees join, and a re-plan after
                        a conflict took a 23 m detour on a 94 m way home (gen-medium-203), where a second
                        query costs some 30 ms and the way home has no battery to spare.
    retry_excess_m:     and only while the plan is more than this longer than the straight line (the
                        way home's short legs along the field are not asked three times).
    retrace_spacing_m:  the ways home along CheckPower's field and along the flown trajectory are thinned
                        to a waypoint every this (metres).
    home_tolerance_m:   the drone is home within this distance of its home point (metres).
    roomy_margin_m:     every query is first planned with this much clearance beyond the required one
                        (metres; 0 = off), so that the noise of the next scans along a wall narrows the
                        path's slack before it conflicts (see `motion_planner.py`); where that finds no
                        path, at the required clearance.
    roomy_time_share:   the share of a query's time limit the roomy try may take.
    roomy_endpoint_m:   the required clearance suffices within this (a box's half-width, metres) of the
                        start and the goal: the drone may be stopped next to a wall, a goal may be narrow.
    """

    max_replans: int = 5
    scan_spacing_m: float | None = None
    reserve_s: float = 30.0
    reserve_fraction: float = 0.0
    allowance_s: float = 0.0
    home_reserve_fraction: float = 0.0
    planning_time_s: float | None = None
    check_power: bool = True
    home_coarsen: int = 1
    max_recovery_m: float = 1.5
    display_points: int = 2000
    frontiers_event_period_s: float = 1.0
    frontiers_event_min_wall_s: float = 0.5
    stop_short_m: float = 1.0
    part_step_m: float = 0.5
    min_part_m: float = 2.0
    part_margin_s: float = 2.0
    grid_stretch: float = 1.15
    grid_slack_m: float = 1.0
    round_factor: float = 2.0
    round_slack_m: float = 8.0
    homeward_planning_time_s: float = 2.0
    plan_tries: int = 1
    homeward_plan_tries: int = 3
    retry_excess_m: float = 1.0
    retrace_spacing_m: float = 3.0
    home_tolerance_m: float = 0.5
    roomy_margin_m: float = 0.2
    roomy_time_share: float = 0.25
    roomy_endpoint_m: float = 0.6

    def power(self, battery_s: float, path_m: float, home_m: float, speed_mps: float) -> PowerEstimate:
        """CheckPower's estimate with these reserves: `path_m` then `home_m` at `speed_mps`."""
        return estimate_power(battery_s, path_m, home_m, speed_mps, self.reserve_s, self.reserve_fraction,
                              self.allowance_s, self.home_reserve_fraction)

    def affordable_m(self, battery_s: float, speed_mps: float) -> float:
        """Metres of flight (out and home together) the battery affords beyond the reserves, >= 0 (the share
        of the way home kept back is not counted: this is a bound from above, the way home's length
        unknown here)."""
        return max(self.power(battery_s, 0.0, 0.0, speed_mps).margin_s * speed_mps, 0.0)

    def homeward(self) -> NavParams:
        """These parameters for the way home: no CheckPower, and more planning time."""
        return replace(self, check_power=False, planning_time_s=self.homeward_planning_time_s,
                       plan_tries=self.homeward_plan_tries)
