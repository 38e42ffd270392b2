"""seen_close_up and seen_in_open_view: a frontier the camera had in view from close by, or in open view
from where its rays resolve a voxel, is not a goal (FrontierParams.seen_close_m, resolving_rays)."""

from types import SimpleNamespace

import numpy as np
import pytest

from explorer.mapping import UNKNOWN
from explorer.mission.frontier_goals import resolving_distance_m, seen_close_up, seen_in_open_view, usable_clusters
from explorer.mission.memory import ExplorationMemory
from explorer.mission.policy import FrontierParams
from explorer.scene import SensorSpec
from explorer.world import HazardMemory, ScanOrigins

PARAMS = FrontierParams()
CLOSE = PARAMS.seen_close_m


def _world(origins):
    scan_origins = ScanOrigins(spacing_m=0.0)
    for origin in origins:
        scan_origins.add(np.asarray(origin, dtype=np.float64))
    unknown = SimpleNamespace(resolution_m=0.2, states_at=lambda points: np.full(len(points), UNKNOWN))
    return SimpleNamespace(scan_origins=scan_origins, frontiers=SimpleNamespace(excluded_ids=set()),
                           surfaces=SimpleNamespace(is_skin=lambda c: False), hazards=HazardMemory(), vmap=unknown)


def test_point_in_view_close_by_counts_as_seen():
    assert seen_close_up(_world([[0.0, 0.0, 1.0]]), np.array([1.5, 0.0, 1.3]), CLOSE, 90.0)  # 1.5 m, 11 deg up


def test_point_beyond_the_radius_does_not():
    assert not seen_close_up(_world([[0.0, 0.0, 1.0]]), np.array([CLOSE + 0.3, 0.0, 1.0]), CLOSE, 90.0)


def test_blind_cone_straight_below_does_not_count():
    world = _world([[0.0, 0.0, 1.5]])
    assert not seen_close_up(world, np.array([0.3, 0.0, 0.0]), CLOSE, 90.0)  # 79 degrees down, outside +-45
    assert seen_close_up(world, np.array([0.3, 0.0, 0.0]), CLOSE, 180.0)


def test_any_close_origin_with_a_view_is_enough_and_no_scan_means_unseen():
    world = _world([[0.0, 0.0, 2.5], [1.2, 0.0, 1.0]])  # the first sees it from above, the second level
    assert seen_close_up(world, np.array([0.0, 0.0, 1.0]), CLOSE, 90.0)
    assert not seen_close_up(_world([]), np.array([0.0, 0.0, 1.0]), CLOSE, 90.0)


def _cluster(cid, size, centroid):
    return SimpleNamespace(id=cid, size=size, direction=np.array([1.0, 0.0, 0.0]), centroid=np.asarray(centroid))


def test_a_small_patch_is_a_leftover_from_farther_than_an_opening():
    """usable_clusters: a patch smaller than an opening seen from 2.5 m is no goal any more (flights
    to such patches gained under 1 m3), an opening seen from as far still is."""
    world = _world([[0.0, 0.0, 1.0]])
    at = [CLOSE + 0.5, 0.0, 1.0]
    assert PARAMS.small_seen_close_m > CLOSE + 0.5
    small, opening = _cluster(1, PARAMS.opening_min_voxels - 1, at), _cluster(2, PARAMS.opening_min_voxels, at)
    far_small = _cluster(3, PARAMS.opening_min_voxels - 1, [PARAMS.small_seen_close_m + 0.5, 0.0, 1.0])
    usable = usable_clusters(world, ExplorationMemory(), [small, opening, far_small], PARAMS,
                             SensorSpec(v_fov_deg=90.0))
    assert [c.id for c in usable] == [2, 3]


def _open_world(origins, states):
    from tests.planning.plan_fixtures import GridMap

    world = _world(origins)
    world.vmap = GridMap(states)
    return world


def _free_room() -> np.ndarray:
    from explorer.mapping import FREE

    return np.full((60, 20, 20), FREE, np.int8)  # 12 x 4 x 4 m of known free space at 0.2 m


def test_the_resolving_distance_follows_the_sensor_and_the_map():
    assert resolving_distance_m(SensorSpec(h_res_deg=1.0, v_res_deg=1.0), 0.2, 2.0) == pytest.approx(5.73, abs=0.01)
    assert resolving_distance_m(SensorSpec(h_res_deg=0.5, v_res_deg=1.0), 0.2, 2.0) == pytest.approx(5.73, abs=0.01)
    assert resolving_distance_m(SensorSpec(h_res_deg=0.5, v_res_deg=0.5), 0.1, 2.0) == pytest.approx(5.73, abs=0.01)


def test_a_frontier_in_open_view_within_the_resolving_distance_was_seen():
    """From 5 m with known free space all the way the rays fell 0.09 m apart on it: seen. Farther than
    the radius, or outside the vertical field of view, it was not."""
    point = np.array([10.1, 2.1, 2.1])
    assert seen_in_open_view(_open_world([[5.1, 2.1, 2.1]], _free_room()), point, 5.73, 90.0)
    assert not seen_in_open_view(_open_world([[3.9, 2.1, 2.1]], _free_room()), point, 5.73, 90.0)
    assert not seen_in_open_view(_open_world([[9.5, 2.1, 0.1]], _free_room()), point, 5.73, 90.0)  # 73 deg up


def test_a_wall_or_unknown_space_between_hides_it():
    from explorer.mapping import OCCUPIED, UNKNOWN

    point = np.array([10.1, 2.1, 2.1])
    for state in (OCCUPIED, UNKNOWN):
        states = _free_room()
        states[37, :, :] = state  # a wall across the room at x = 7.4 m
        assert not seen_in_open_view(_open_world([[5.1, 2.1, 2.1]], states), point, 5.73, 90.0)
        # ... but any origin with the view is enough, however many are hidden
        assert seen_in_open_view(_open_world([[5.1, 2.1, 2.1], [6.1, 2.1, 2.1], [8.1, 2.1, 2.1]], states),
                                 point, 5.73, 90.0, batch=1)


def test_an_opening_seen_in_open_view_is_no_goal_but_one_out_of_view_still_is():
    """usable_clusters: a patch the camera had in open view within the resolving distance and that is
    still a frontier is one its rays cannot resolve; the same patch behind a wall is still a goal."""
    opening = _cluster(7, PARAMS.opening_min_voxels + 50, [10.1, 2.1, 2.1])
    sensor = SensorSpec()
    seen = _open_world([[5.1, 2.1, 2.1]], _free_room())
    assert usable_clusters(seen, ExplorationMemory(), [opening], PARAMS, sensor) == []
    from explorer.mapping import OCCUPIED

    states = _free_room()
    states[37, :, :] = OCCUPIED
    hidden = _open_world([[5.1, 2.1, 2.1]], states)
    assert [c.id for c in usable_clusters(hidden, ExplorationMemory(), [opening], PARAMS, sensor)] == [7]
