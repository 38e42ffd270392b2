"""The end of a budget: how far along a flight that CheckPower refused the drone could still fly and
come home with its reserve (`AffordablePart`), and when planning a goal could change nothing (a sure
refusal). Under a budget the strategies' last goals are refused whole, and the drone came home with its
margin unspent; flying part of the way still brings the goal's frontier into the camera's range."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.planning.params import NavParams


@dataclass(frozen=True)
class AffordablePart:
    """How far along a path CheckPower refused the drone could fly and still come home with the
    reserve: `point` (3,), `flown_m` along the path from `start` (3,), `short_of_goal_m` left to the
    goal."""

    start: np.ndarray
    point: np.ndarray
    flown_m: float
    short_of_goal_m: float


def affordable_part(path: np.ndarray, home_m: np.ndarray, battery_s: float, params: NavParams,
                    speed_mps: float) -> AffordablePart | None:
    """The farthest point of `path` (k, 3) whose length along the path plus `home_m` (k,) (the way home
    from each point) CheckPower would accept with params.part_margin_s less battery; None when that
    point is nearer than params.min_part_m along the path."""
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    best = None
    for i in range(len(path)):
        est = params.power(battery_s - params.part_margin_s, float(along[i]), float(home_m[i]), speed_mps)
        if est.ok and along[i] >= params.min_part_m:
            best = i
    if best is None:
        return None
    return AffordablePart(start=path[0].copy(), point=path[best].copy(), flown_m=float(along[best]),
                          short_of_goal_m=float(along[-1] - along[best]))


def sure_refusal(kept: list[AffordablePart], here: np.ndarray, goal: np.ndarray, home_at_goal_m: float,
                 battery_s: float, speed_mps: float, params: NavParams) -> bool:
    """Whether planning a flight from `here` to `goal` ((3,) metres) could change nothing: CheckPower
    must refuse any path to it, and no affordable part of such a path could end nearer its goal than a
    part already `kept` from here (the one the end of the budget would fly). The end of a budget, where
    every strategy planned two or three more flights only to have them refused.

    CheckPower: no path is shorter than the straight line, and the way home is read where CheckPower
    reads it, at the goal (`home_at_goal_m`; a goal off the field is planned: nothing bounds its part).
    The part: a point p of a path of length L, `along` from here and s = L - along short of the goal, is
    affordable when along + home(p) <= B (the metres the battery affords, as `affordable_part` counts
    them); the way home from p is at least home(goal) - d(p, goal) with the field's grid distance d at
    most grid_stretch times the path's s plus grid_slack_m, so s >= (L + home(goal) - B - slack) /
    (1 + stretch), L >= the straight line. With a share f of the way home kept back, the way home
    counts k = 1 + f times: s >= (L + k (home(goal) - slack) - B) / (1 + k stretch)."""
    if not kept or not np.isfinite(home_at_goal_m):
        return False
    straight_m = float(np.linalg.norm(goal - here))
    if params.power(battery_s, straight_m, home_at_goal_m, speed_mps).ok:
        return False
    afford_m = params.affordable_m(battery_s - params.part_margin_s, speed_mps)
    home_weight = 1.0 + params.home_reserve_fraction
    short_at_least = ((straight_m + home_weight * (home_at_goal_m - params.grid_slack_m) - afford_m)
                      / (1.0 + home_weight * params.grid_stretch))
    return min(part.short_of_goal_m for part in kept) <= short_at_least
