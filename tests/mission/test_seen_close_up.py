"""seen_close_up: a frontier the camera had in view from close by is not a goal
(FrontierParams.seen_close_m)."""

from types import SimpleNamespace

import numpy as np

from explorer.mission.frontier_goals import seen_close_up, usable_clusters
from explorer.mission.memory import ExplorationMemory
from explorer.mission.policy import FrontierParams
from explorer.world import HazardMemory, ScanOrigins

PARAMS = FrontierParams()
CLOSE = PARAMS.seen_close_m


def _world(origins):
    scan_origins = ScanOrigins(spacing_m=0.0)
    for origin in origins:
        scan_origins.add(np.asarray(origin, dtype=np.float64))
    return SimpleNamespace(scan_origins=scan_origins, frontiers=SimpleNamespace(excluded_ids=set()),
                           surfaces=SimpleNamespace(is_skin=lambda c: False), hazards=HazardMemory())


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
    usable = usable_clusters(world, ExplorationMemory(), [small, opening, far_small], PARAMS, 90.0)
    assert [c.id for c in usable] == [2, 3]
