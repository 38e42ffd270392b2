"""CheckPower arithmetic and geodesic costs through known free space."""

from __future__ import annotations

import numpy as np
import pytest
from plan_fixtures import FREE, OCCUPIED, GridMap

from explorer.planning import (
    GeodesicField,
    ValidityChecker,
    check_power,
    cost_matrix,
    estimate_power,
    path_costs,
)

RADIUS = 0.3


def l_corridor() -> GridMap:
    """An L of 2 m wide corridors (0.2 m voxels): along x from 0 to 12 m, then along y up to 10 m."""
    g = np.full((62, 52, 12), OCCUPIED, np.int8)
    g[1:61, 1:11, 1:11] = FREE
    g[51:61, 1:51, 1:11] = FREE
    g[20:30, 30:40, 1:11] = FREE  # a sealed chamber, not connected
    return GridMap(g)


def test_check_power_covers_path_home_and_reserve():
    assert check_power(100.0, path_length_m=40.0, home_cost_m=40.0, speed_mps=1.0, reserve_s=20.0)
    assert not check_power(100.0, path_length_m=40.0, home_cost_m=45.0, speed_mps=1.0, reserve_s=20.0)
    assert check_power(100.0, 40.0, 45.0, speed_mps=2.0, reserve_s=20.0)
    assert not check_power(100.0, 40.0, 40.0, 1.0, reserve_s=0.0, reserve_fraction=0.25)
    assert not check_power(1e6, 1.0, np.inf, 1.0), "no known way home: refuse"
    est = estimate_power(100.0, 40.0, 30.0, 1.0, reserve_s=10.0, allowance_s=5.0)
    assert est.required_s == pytest.approx(85.0) and est.margin_s == pytest.approx(15.0) and est.ok


def test_geodesic_distance_follows_the_corridor():
    vmap = l_corridor()
    validity = ValidityChecker(vmap, RADIUS)
    start, corner_end = np.array([1.0, 1.1, 1.1]), np.array([11.2, 9.5, 1.1])
    field = GeodesicField(validity, start)
    d = field.distance_at(np.stack([start, corner_end, [5.0, 7.0, 1.1]]))
    # along the L: about 10.2 m then 8.4 m, far more than the 13.2 m straight line
    assert 17.0 < d[1] < 19.5 and d[0] < 0.5
    assert np.isinf(d[2]), "the sealed chamber is not reachable"
    coarse = GeodesicField(validity, start, coarsen=2).distance_at(corner_end[None])[0]
    assert abs(coarse - d[1]) < 0.15 * d[1]


def test_cost_matrix_is_symmetric_and_matches_single_fields():
    validity = ValidityChecker(l_corridor(), RADIUS)
    pts = np.array([[1.0, 1.1, 1.1], [6.0, 1.1, 1.1], [11.2, 9.5, 1.1]])
    m = cost_matrix(validity, pts)
    assert np.allclose(m, m.T) and np.allclose(np.diag(m), 0.0)
    assert np.allclose(m[0, 1:], path_costs(validity, pts[0], pts[1:]))
    assert m[0, 2] == pytest.approx(m[0, 1] + m[1, 2], rel=0.05)  # the middle point is on the way


def test_empty_map_field_is_infinite():
    validity = ValidityChecker(GridMap(np.zeros((10, 10, 10), np.int8)), RADIUS)
    assert np.isinf(GeodesicField(validity, np.ones(3)).distance_at(np.ones((2, 3)))).all()


@pytest.mark.parametrize("factor", [1, 2, 3])
def test_coarsening_marks_a_cell_when_any_voxel_is_passable(factor):
    from explorer.planning.geodesic import _coarsen_any

    mask = np.random.default_rng(factor).random((7, 10, 5)) < 0.05
    pad = [(0, (-n) % factor) for n in mask.shape]
    m = np.pad(mask, pad)
    nx, ny, nz = (s // factor for s in m.shape)
    expected = m.reshape(nx, factor, ny, factor, nz, factor).any(axis=(1, 3, 5))
    out = _coarsen_any(mask, factor)
    assert out.dtype == bool and np.array_equal(out, expected)
    assert out is not mask and not np.shares_memory(out, mask)


def test_the_way_to_the_source_follows_the_corridor_and_costs_what_the_field_says():
    validity = ValidityChecker(l_corridor(), RADIUS)
    start, corner_end = np.array([1.0, 1.1, 1.1]), np.array([11.2, 9.5, 1.1])
    field = GeodesicField(validity, start)
    way = field.way_to_source(corner_end)
    assert np.linalg.norm(way[0] - corner_end) < 1.0 and np.linalg.norm(way[-1] - start) < 1.0
    length = float(np.sum(np.linalg.norm(np.diff(way, axis=0), axis=1)))
    assert length == pytest.approx(field.distance_at(corner_end[None])[0], abs=1.0)
    assert np.all(validity.vmap.states_at(way) == FREE), "every cell of the way is known free"
    assert len(field.way_to_source(np.array([5.0, 7.0, 1.1]))) == 0, "the sealed chamber has no way"


def test_a_share_of_the_way_home_is_kept_back():
    # 40 out, 40 home, 10 fixed and a quarter of the way home: 100 s exactly
    assert check_power(100.0, 40.0, 40.0, 1.0, reserve_s=10.0, home_reserve_fraction=0.25)
    assert not check_power(100.0, 40.0, 41.0, 1.0, reserve_s=10.0, home_reserve_fraction=0.25)
    est = estimate_power(100.0, 10.0, 60.0, 2.0, reserve_s=10.0, home_reserve_fraction=0.25)
    assert est.home_s == pytest.approx(30.0) and est.reserve_s == pytest.approx(17.5)
    assert not check_power(1e6, 1.0, np.inf, 1.0, home_reserve_fraction=0.25), "no known way home: refuse"
    assert np.isfinite(estimate_power(1e6, 1.0, np.inf, 1.0).reserve_s), "0 x inf is not a reserve"
