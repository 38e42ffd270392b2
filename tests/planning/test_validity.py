"""ValidityChecker: the requirement, the planning snapshot and its in-place refresh, nearest valid state."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from plan_fixtures import FREE, OCCUPIED, room_grid

from explorer.planning import ValidityChecker, densify, path_length


def test_snapshot_refreshes_around_noted_updates_and_rebuilds_on_unnoted_ones():
    vmap = room_grid()
    checker = ValidityChecker(vmap, 0.3)
    p = np.array([[6.0, 4.0, 1.5]])
    snap = checker.snapshot()
    assert snap.is_valid(p)[0] and checker.full_rebuilds == 1
    idx, _ = vmap.world_to_index(p)
    vmap.grid[tuple(idx[0])] = OCCUPIED  # a new obstacle at p
    vmap.refresh()
    checker.note_update(SimpleNamespace(lo=idx[0], hi=idx[0], changed_voxels=1))
    assert not checker.snapshot().is_valid(p)[0] and checker.full_rebuilds == 1  # refreshed in place
    vmap.grid[tuple(idx[0])] = FREE  # changed again, nobody told the checker
    vmap.refresh()
    assert checker.snapshot().is_valid(p)[0] and checker.full_rebuilds == 2
    # the OMPL callback reads the same bits
    counter = [0]
    assert checker.snapshot().make_callback(counter)(p[0]) and counter[0] == 1


def test_live_validity_matches_snapshot_and_requirement():
    vmap = room_grid()
    checker = ValidityChecker(vmap, 0.3, safety_margin_m=0.1)
    pts = np.random.default_rng(0).uniform([0, 0, 0], [12, 8, 3], (2000, 3))
    assert np.array_equal(checker.is_valid(pts), checker.snapshot().is_valid(pts))
    clearance = vmap.clearance_at(pts)
    assert np.array_equal(checker.is_valid(pts), clearance >= 0.5 - 1e-3)


def test_nearest_valid_state_stays_in_free_space_and_densify():
    vmap = room_grid()
    checker = ValidityChecker(vmap, 0.3)
    near_wall = np.array([6.0, 0.25, 1.5])
    moved = checker.nearest_valid_state(near_wall, toward=np.array([6.0, 4.0, 1.5]))
    assert checker.is_valid(moved[None])[0] and 0.2 < np.linalg.norm(moved - near_wall) < 0.6
    assert checker.nearest_valid_state(np.array([6.0, 4.0, 10.0])) is None  # outside the map
    path = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.0, 2.0, 0]])
    d = densify(path, 0.3)
    assert np.allclose(d[0], path[0]) and np.allclose(d[-1], path[-1])
    assert np.linalg.norm(np.diff(d, axis=0), axis=1).max() <= 0.3 + 1e-9
    assert path_length(d) == np.float64(3.0)


def test_subclass_with_extra_conditions_gets_fresh_snapshots():
    class NoFlyBox(ValidityChecker):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.banned = False

        def valid_box(self, lo, hi):
            mask = super().valid_box(lo, hi)
            if self.banned:
                mask[:] = False
            return mask

    checker = NoFlyBox(room_grid(), 0.3)
    p = np.array([[6.0, 4.0, 1.5]])
    assert checker.snapshot().is_valid(p)[0]
    checker.banned = True  # no map change: only the subclass knows
    assert not checker.snapshot().is_valid(p)[0]


def test_nearest_valid_state_of_a_point_far_outside_the_map_is_none():
    checker = ValidityChecker(room_grid(), 0.3)
    assert checker.nearest_valid_state(np.array([6.0, 30.0, 1.5])) is None
    assert checker.nearest_valid_state(np.array([6.0, 9.0, 1.5]), max_radius_m=3.0) is not None
