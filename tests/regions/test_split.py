"""Large chambers are cut into map-fixed tiles (regions/split.py): a hall becomes pieces of about the
sensor's reach, a small chamber stays whole, and a piece keeps its id as the hall is seen further."""

from __future__ import annotations

import numpy as np
from test_regions_support import GridMap, carve, tunnel_x

from explorer.regions import RegionParams, RegionTracker, RegionType, SegmentParams, Shape
from explorer.regions.split import split_chambers

RES = 0.2
# a hall 36 x 14 x 5 m with a tunnel off its east end
HALL = [((2, 2, 1), (38, 16, 6)), tunnel_x(38, 46, 9, 2.5)]


def _voids(tracker: RegionTracker) -> list:
    return [r for r in tracker.regions.values() if r.known and r.type == RegionType.VOID]


def test_split_chambers_cuts_at_fixed_tiles_and_keeps_the_largest_piece_its_label():
    labels = np.zeros((30, 10, 4), np.int32)
    labels[1:29, 1:9, :] = 1          # a chamber 28 voxels long
    labels[0, :, :] = 2               # something else beside it
    shapes = [Shape.CHAMBER, Shape.TUNNEL]
    added = split_chambers(labels, shapes, tile_vox=10, grid_offset=np.zeros(3, np.int64), min_piece_vox=40)
    assert added == 2 and shapes[2:] == [Shape.CHAMBER, Shape.CHAMBER]
    assert labels[15, 4, 2] == 1       # the middle tile's piece, the largest, keeps the label
    assert (labels[0] == 2).all()     # other labels untouched
    for piece in (1, 3, 4):           # every piece within one tile along x
        xs = np.nonzero((labels == piece).any(axis=(1, 2)))[0]
        assert xs.min() // 10 == xs.max() // 10


def test_slivers_join_their_neighbour_and_short_chambers_stay_whole():
    labels = np.zeros((22, 10, 4), np.int32)
    labels[0:21, 1:9, :] = 1          # tiles 0-9, 10-19 and a one-voxel sliver at x = 20
    shapes = [Shape.CHAMBER]
    assert split_chambers(labels, shapes, 10, np.zeros(3, np.int64), min_piece_vox=40) == 1
    assert labels[20, 1, 0] == labels[19, 1, 0]
    short = np.ones((9, 9, 4), np.int32)
    assert split_chambers(short, [Shape.CHAMBER], 10, np.zeros(3, np.int64), 40) == 0
    tunnel = np.ones((40, 4, 4), np.int32)
    assert split_chambers(tunnel, [Shape.TUNNEL], 10, np.zeros(3, np.int64), 40) == 0


def test_a_hall_becomes_pieces_of_the_sensor_range_and_a_whole_hall_without_splitting():
    states = carve((48, 18, 7), RES, HALL)
    split = RegionTracker(GridMap(states, RES), robot_radius_m=0.3, sensor_range_m=10.0)
    split.update(np.array([20.0, 9.0, 3.0]), [], 0.0)
    whole = RegionTracker(GridMap(states, RES), robot_radius_m=0.3, sensor_range_m=10.0,
                          params=RegionParams(segment=SegmentParams(chamber_tile_m=0.0)))
    whole.update(np.array([20.0, 9.0, 3.0]), [], 0.0)
    assert len(_voids(whole)) == 1
    pieces = _voids(split)
    assert len(pieces) >= 4
    assert abs(sum(r.volume_m3 for r in pieces) - _voids(whole)[0].volume_m3) < 1.0
    for r in pieces:                  # each piece within about one tile (slivers may overhang)
        assert np.all(r.bbox_max - r.bbox_min <= 10.0 + 3.0)
    ids = {r.id for r in pieces}
    joined = [e for e in split.entrances.values() if set(e.regions) <= ids]
    assert joined and all(e.width_m > 2.0 for e in joined)   # pieces meet through wide entrances
    east = split.region_at(np.array([43.0, 9.0, 2.5]))
    assert east is not None and split.regions[east].type == RegionType.BRANCH


def test_a_piece_keeps_its_id_as_the_hall_is_seen_further():
    seen_half = carve((48, 18, 7), RES, HALL, unknown_boxes=[((22, 0, 0), (48, 18, 7))])
    vmap = GridMap(seen_half, RES)
    tracker = RegionTracker(vmap, robot_radius_m=0.3, sensor_range_m=10.0)
    tracker.update(np.array([8.0, 9.0, 3.0]), [], 0.0)
    west = tracker.region_at(np.array([5.0, 9.0, 3.0]))
    vmap.states_grid = carve((48, 18, 7), RES, HALL)
    tracker.update(np.array([20.0, 9.0, 3.0]), [], 10.0)
    assert tracker.region_at(np.array([5.0, 9.0, 3.0])) == west


def _absorb_in_whole_box(pieces: np.ndarray, min_piece_vox: int) -> None:
    """The reference: `_absorb_slivers` with every dilation over the whole grid."""
    from scipy import ndimage

    conn = np.ones((3, 3, 3), bool)
    while True:
        ids, counts = np.unique(pieces[pieces > 0], return_counts=True)
        small = [(c, i) for i, c in zip(ids.tolist(), counts.tolist(), strict=True) if c < min_piece_vox]
        if not small or len(ids) < 2:
            return
        moved = False
        for _, piece in sorted(small):
            mask = pieces == piece
            touching = pieces[ndimage.binary_dilation(mask, structure=conn) & ~mask & (pieces > 0)]
            if len(touching):
                pieces[mask] = np.bincount(touching).argmax()
                moved = True
        if not moved:
            return


def test_slivers_absorbed_in_their_own_boxes_as_in_the_whole_grid():
    """Each sliver is looked at in its bounding box grown by a voxel (a piece that absorbed another
    keeps both boxes): the same pieces as dilating the whole chamber's box every time."""
    from scipy import ndimage

    from explorer.regions.split import _absorb_slivers, _tile_pieces

    rng = np.random.default_rng(7)
    for _ in range(60):
        shape = tuple(int(n) for n in rng.integers(4, 24, 3))
        mask = ndimage.binary_opening(rng.random(shape) < rng.uniform(0.3, 0.9)) | (rng.random(shape) < 0.05)
        tile = int(rng.integers(2, 7))
        pieces = _tile_pieces(mask, rng.integers(0, 20, 3), tile)
        min_vox = int(rng.integers(1, tile**3 + 5))
        windowed, whole = pieces.copy(), pieces.copy()
        _absorb_slivers(windowed, min_vox)
        _absorb_in_whole_box(whole, min_vox)
        assert np.array_equal(windowed, whole)
