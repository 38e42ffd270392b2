"""The part of a refused flight the battery still affords (flown at the end of a budget): the farthest
point along the path from which the way home still fits, with the reserve and a re-planning margin."""

from __future__ import annotations

import numpy as np
import pytest

from explorer.planning import NavParams
from explorer.planning.affordable import AffordablePart, affordable_part, sure_refusal

# a straight tunnel: home at x = 0, the refused path from x = 10 out to x = 20, sampled every 0.5 m
PATH = np.stack([np.arange(10.0, 20.01, 0.5), np.zeros(21), np.ones(21)], axis=1)
HOME_M = PATH[:, 0].copy()
PARAMS = NavParams(reserve_s=5.0, allowance_s=0.0)
PART_MARGIN_S, MIN_PART_M = PARAMS.part_margin_s, PARAMS.min_part_m


@pytest.mark.parametrize(("battery_s", "flown_m"), [(30.0, 6.5), (24.0, 3.5), (21.0, 2.0)])
def test_the_farthest_point_whose_way_home_fits(battery_s, flown_m):
    # along + (10 + along) + reserve 5 <= battery - margin 2, at 1 m/s
    part = affordable_part(PATH, HOME_M, battery_s, PARAMS, speed_mps=1.0)
    assert part is not None
    assert part.flown_m == pytest.approx(flown_m)
    assert part.point == pytest.approx([10.0 + flown_m, 0.0, 1.0])
    assert part.short_of_goal_m == pytest.approx(10.0 - flown_m)
    assert np.array_equal(part.start, PATH[0])
    spent = part.flown_m + HOME_M[0] + part.flown_m + PARAMS.reserve_s + PART_MARGIN_S
    assert spent <= battery_s


def test_too_short_a_part_is_not_worth_flying():
    assert affordable_part(PATH, HOME_M, 20.0, PARAMS, speed_mps=1.0) is None  # 1.5 m < MIN_PART_M
    assert MIN_PART_M == 2.0


def test_a_point_with_no_known_way_home_is_never_chosen():
    home = HOME_M.copy()
    home[8:] = np.inf  # beyond x = 14 the map knows no way back
    part = affordable_part(PATH, home, 100.0, PARAMS, speed_mps=1.0)
    assert part is not None and part.flown_m == pytest.approx(3.5)


def test_a_share_of_the_way_home_is_kept_back_too():
    # with a quarter of the way home kept back: along + 1.25 (10 + along) + 5 <= 30 - 2 -> along <= 4.67
    params = NavParams(reserve_s=5.0, allowance_s=0.0, home_reserve_fraction=0.25)
    part = affordable_part(PATH, HOME_M, 30.0, params, speed_mps=1.0)
    assert part is not None and part.flown_m == pytest.approx(4.5)


@pytest.mark.parametrize("home_share", [0.0, 0.25, 1.0])
def test_a_sure_refusal_never_hides_a_part_that_would_end_nearer_its_goal(home_share):
    """sure_refusal skips planning when no part of any path could end nearer its goal than a part
    kept. Its bound must hold for every way home the field allows (at most grid_stretch times the
    distance plus grid_slack_m shorter than at the goal): here, straight paths whose way home shrinks
    towards the drone as fast as that allows, against kept parts of every length."""
    rng = np.random.default_rng(7)
    params = NavParams(reserve_s=5.0, allowance_s=0.0, home_reserve_fraction=home_share)
    here = np.zeros(3)
    refused = 0
    for _ in range(300):
        length = rng.uniform(5.0, 60.0)
        goal = np.array([length, 0.0, 0.0])
        home_at_goal = rng.uniform(5.0, 80.0)
        battery = rng.uniform(10.0, 150.0)
        along = np.linspace(0.0, length, 121)
        short = length - along
        path = np.stack([along, np.zeros_like(along), np.zeros_like(along)], axis=1)
        home = np.maximum(home_at_goal - params.grid_stretch * short - params.grid_slack_m, 0.0)
        part = affordable_part(path, home, battery, params, speed_mps=1.0)
        kept_short = rng.uniform(0.0, length)
        kept = [AffordablePart(here, here, 0.0, kept_short)]
        if sure_refusal(kept, here, goal, home_at_goal, battery, 1.0, params):
            refused += 1
            assert part is None or part.short_of_goal_m >= kept_short - 1e-9, (length, home_at_goal, battery)
    assert refused > 30, "the draw must test the bound, not only pass it by"
