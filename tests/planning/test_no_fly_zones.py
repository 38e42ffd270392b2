"""The no-fly zones around sensed hazards (HazardMemory + HazardAwareValidity) hold everywhere the
planner's validity is asked: live checks, the planning snapshot, and the goal snapping of SetGoal."""

from __future__ import annotations

import numpy as np
from plan_fixtures import room_grid

from explorer.common.scan import HazardObservation
from explorer.planning import HazardAwareValidity, ValidityChecker
from explorer.world.hazards import HazardMemory


def fog_at(point) -> HazardMemory:
    hazards = HazardMemory(cell_m=0.4, margin_m=1.0)
    p = np.asarray(point, float)
    hazards.add([HazardObservation("vision", "fog", p, rays=1, points=p[None].astype(np.float32))])
    return hazards


def test_a_state_near_a_sensed_hazard_is_invalid_live_and_in_the_snapshot():
    hazards = fog_at((6.0, 4.0, 1.5))
    checker = HazardAwareValidity(ValidityChecker(room_grid(), 0.3), hazards)
    vmap = checker.vmap
    idx = np.random.default_rng(0).integers(0, vmap.shape, (3000, 3))
    pts = np.asarray(vmap.index_to_world(idx))  # voxel centres: what the snapshot's bits stand for
    live = checker.is_valid(pts)
    assert np.array_equal(live, checker.snapshot().is_valid(pts))
    cell = hazards.cells()[0][0]  # the sensed point's cell: the zone is the margin around it
    away = np.linalg.norm(pts - cell, axis=1)
    assert not live[away < hazards.margin_m].any()
    assert live[away > 2.0].any()


def test_the_nearest_valid_state_of_a_point_in_a_no_fly_zone_lies_outside_it():
    """An inspection goal at a hazard's entrance is snapped to a valid state: the one found must be
    valid with the zones too, or the planner (which checks them) refuses the goal it is given."""
    hazards = fog_at((6.0, 4.0, 1.5))
    checker = HazardAwareValidity(ValidityChecker(room_grid(), 0.3), hazards)
    inside = np.array([6.6, 4.0, 1.5])
    assert not checker.is_valid(inside[None])[0]
    moved = checker.nearest_valid_state(inside, toward=np.array([10.0, 4.0, 1.5]))
    assert moved is not None
    assert checker.is_valid(moved[None])[0] and checker.snapshot().is_valid(moved[None])[0]
    assert not hazards.too_close(moved[None])[0]
    assert np.linalg.norm(moved - inside) < 1.5  # the nearest way out, on the drone's side
    assert moved[0] > 6.6
