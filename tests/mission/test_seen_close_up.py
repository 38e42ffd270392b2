"""seen_close_up: a frontier the camera had in view from close by is not a goal (explore.SEEN_CLOSE_M)."""

from types import SimpleNamespace

import numpy as np
from scipy.spatial import cKDTree

from explorer.mission.explore import (
    OPENING_MIN_VOXELS,
    SEEN_CLOSE_M,
    SMALL_SEEN_CLOSE_M,
    seen_close_up,
    usable_clusters,
)


def _ctx(origins, v_fov_deg=90.0):
    tree = cKDTree(np.asarray(origins, dtype=np.float64)) if origins else None
    sensor = SimpleNamespace(v_fov_deg=v_fov_deg)
    return SimpleNamespace(scan_origins_tree=lambda: tree, scene=SimpleNamespace(sensor=sensor))


def test_point_in_view_close_by_counts_as_seen():
    ctx = _ctx([[0.0, 0.0, 1.0]])
    assert seen_close_up(ctx, np.array([1.5, 0.0, 1.3]))  # 1.5 m away, 11 degrees up


def test_point_beyond_the_radius_does_not():
    ctx = _ctx([[0.0, 0.0, 1.0]])
    assert not seen_close_up(ctx, np.array([SEEN_CLOSE_M + 0.3, 0.0, 1.0]))


def test_blind_cone_straight_below_does_not_count():
    ctx = _ctx([[0.0, 0.0, 1.5]])
    assert not seen_close_up(ctx, np.array([0.3, 0.0, 0.0]))  # 79 degrees down, outside +-45
    assert seen_close_up(_ctx([[0.0, 0.0, 1.5]], v_fov_deg=180.0), np.array([0.3, 0.0, 0.0]))


def test_any_close_origin_with_a_view_is_enough_and_no_scan_means_unseen():
    ctx = _ctx([[0.0, 0.0, 2.5], [1.2, 0.0, 1.0]])  # the first sees it from above, the second level
    assert seen_close_up(ctx, np.array([0.0, 0.0, 1.0]))
    assert not seen_close_up(_ctx([]), np.array([0.0, 0.0, 1.0]))


def _cluster(cid, size, centroid):
    return SimpleNamespace(id=cid, size=size, direction=np.array([1.0, 0.0, 0.0]), centroid=np.asarray(centroid))


def test_a_small_patch_is_a_leftover_from_farther_than_an_opening():
    """usable_clusters: a patch smaller than an opening seen from 2.5 m is no goal any more (flights
    to such patches gained under 1 m3), an opening seen from as far still is."""
    ctx = _ctx([[0.0, 0.0, 1.0]])
    ctx.frontiers = SimpleNamespace(excluded_ids=set())
    ctx.surfaces, ctx.banned_goals = None, []
    ctx.hazards = SimpleNamespace(empty=True)
    at = [SEEN_CLOSE_M + 0.5, 0.0, 1.0]
    assert SEEN_CLOSE_M + 0.5 < SMALL_SEEN_CLOSE_M
    small, opening = _cluster(1, OPENING_MIN_VOXELS - 1, at), _cluster(2, OPENING_MIN_VOXELS, at)
    far_small = _cluster(3, OPENING_MIN_VOXELS - 1, [SMALL_SEEN_CLOSE_M + 0.5, 0.0, 1.0])
    assert [c.id for c in usable_clusters(ctx, [small, opening, far_small])] == [2, 3]
