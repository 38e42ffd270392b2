"""The part of a refused flight the battery still affords (flown at the end of a budget): the farthest
point along the path from which the way home still fits, with the reserve and a re-planning margin."""

from __future__ import annotations

import numpy as np
import pytest

from explorer.planning import NavParams
from explorer.planning.affordable import affordable_part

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
