"""The compiled fast paths of the region segmentation give exactly what the numpy / scipy expressions
they replaced give (on random grids, including degenerate shapes)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from explorer.mapping import FREE, OCCUPIED, UNKNOWN
from explorer.regions import segment_kernels as rk
from explorer.regions.grids import clearance_grid, label_cropped, ridge_owners
from explorer.regions.openings import opening_direction

_CONN6 = ndimage.generate_binary_structure(3, 1)
SHAPES = [(40, 30, 9), (7, 9, 3), (1, 5, 2), (12, 1, 1)]


@pytest.mark.parametrize("shape", SHAPES)
def test_wide_near_is_erosion_then_maximum_filter(shape):
    rng = np.random.default_rng(1)
    for p in (0.3, 0.8, 0.97):
        strict = rng.random(shape) < p
        for r in (0, 1, 3):
            wide = ndimage.binary_erosion(strict, structure=_CONN6, border_value=1)
            ref = ndimage.maximum_filter(wide, size=2 * r + 1, mode="constant", cval=False)
            assert np.array_equal(rk.wide_near(strict, r), ref)


@pytest.mark.parametrize("shape", SHAPES)
def test_cropped_dilation_and_label_counts(shape):
    rng = np.random.default_rng(2)
    seed = rng.random(shape) < 0.02
    mask = rng.random(shape) < 0.6
    for it in (1, 2):
        ref = ndimage.binary_dilation(seed, iterations=it, mask=mask)
        assert np.array_equal(rk.dilate_cropped(seed, it, mask), ref)
    assert not rk.dilate_cropped(np.zeros(shape, bool), 1, mask).any()
    labels = rng.integers(0, 5, shape).astype(np.int32)
    assert np.array_equal(rk.count_labels(labels, 6), np.bincount(labels.ravel(), minlength=7))
    assert np.array_equal(rk.count_labels(labels, 2), np.bincount(labels.ravel(), minlength=3))  # values above n


def test_ridge_owners_matches_the_numpy_expressions():
    rng = np.random.default_rng(3)
    shape = (20, 15, 6)
    owner = np.where(rng.random(shape) < 0.8, rng.integers(0, np.prod(shape), shape), -1).astype(np.int64)
    dist = rng.random(shape).astype(np.float32) * 12
    free = rng.random(shape) < 0.7
    clear = (rng.random(shape) * 3).astype(np.float32)
    code = rng.integers(0, 5, shape).astype(np.int8)
    opn = rng.random(shape).astype(np.float32)
    res = 0.4
    got_code, got_near, got_open = ridge_owners(dist, owner, free, clear, code, opn, res)
    reached = owner >= 0
    nearest = np.where(reached, owner, 0).ravel()
    assert np.array_equal(got_code, np.where(reached, code.ravel()[nearest].reshape(shape), 0))
    ref_near = free & reached & (dist <= 2.0 * clear.ravel()[nearest].reshape(shape) / res + 1.0)
    assert np.array_equal(got_near, ref_near)
    assert np.array_equal(got_open, opn.ravel()[nearest].reshape(shape))


def _direction_reference(fine, lo, voxels):
    local = voxels - lo
    shape = np.asarray(fine.shape)
    local = local[np.all((local >= 0) & (local < shape), axis=1)]
    direction = np.zeros(3)
    if len(local) == 0:
        return direction
    for off in np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]):
        nb = local + off
        ok = np.all((nb >= 0) & (nb < shape), axis=1)
        direction += off * (int((~ok).sum()) + int((fine[tuple(nb[ok].T)] == UNKNOWN).sum()))
    norm = np.linalg.norm(direction)
    return direction / norm if norm > 0 else direction


def test_opening_direction_matches_the_numpy_reference():
    rng = np.random.default_rng(4)
    fine = rng.integers(0, 3, (16, 12, 8)).astype(np.int8)
    lo = np.array([5, -2, 3])
    for k in (1, 5, 40):
        voxels = rng.integers(-1, 18, (k, 3)) + lo
        assert np.array_equal(opening_direction(fine, lo, voxels), _direction_reference(fine, lo, voxels))
    assert not opening_direction(fine, lo, np.zeros((0, 3), np.int64)).any()


def _faces_reference(labels):
    pos_all, lo_all, hi_all = [], [], []
    for axis in range(3):
        a = np.moveaxis(labels, axis, 0)[:-1]
        b = np.moveaxis(labels, axis, 0)[1:]
        m = (a != b) & (a > 0) & (b > 0)
        pos = np.argwhere(m).astype(np.float64)
        pos = pos[:, np.argsort([axis] + [i for i in range(3) if i != axis])]
        pos[:, axis] += 0.5
        pos_all.append(pos)
        lo_all.append(np.minimum(a[m], b[m]))
        hi_all.append(np.maximum(a[m], b[m]))
    return np.concatenate(pos_all), np.concatenate(lo_all), np.concatenate(hi_all)


@pytest.mark.parametrize("shape", SHAPES + [(2, 2, 2)])
def test_interface_faces_in_the_order_of_the_numpy_walk(shape):
    rng = np.random.default_rng(5)
    labels = rng.integers(0, 6, shape).astype(np.int32)
    for got, ref in zip(rk.interface_faces(labels), _faces_reference(labels), strict=True):
        assert np.array_equal(got, ref)


@pytest.mark.parametrize("shape", SHAPES + [(3, 3, 3)])
def test_cropped_labelling_numbers_components_as_ndimage_label(shape):
    rng = np.random.default_rng(6)
    for p in (0.1, 0.4, 0.8):
        mask = rng.random(shape) < p
        for connectivity in (1, 2, 3):
            structure = ndimage.generate_binary_structure(3, connectivity)
            ref, n = ndimage.label(mask, structure=structure)
            got, m = label_cropped(mask, structure)
            assert m == n and np.array_equal(got, ref)


@pytest.mark.parametrize("shape", SHAPES)
def test_box_max_filter_is_scipys_maximum_filter(shape):
    rng = np.random.default_rng(7)
    values = (rng.random(shape) * 3).astype(np.float32)
    values[rng.random(shape) < 0.4] = 0.0
    for r in (1, 3, 5):
        ref = ndimage.maximum_filter(values, size=2 * r + 1, mode="constant", cval=0.0)
        got = rk.box_max_filter(values, r)
        assert got.dtype == ref.dtype and np.array_equal(got, ref)


def test_clearance_grid_is_the_numpy_expression_over_the_edt():
    rng = np.random.default_rng(8)
    states = rng.integers(0, 3, (30, 20, 7)).astype(np.int8)
    states[rng.random(states.shape) < 0.6] = FREE
    big = float(sum(states.shape)) ** 2
    sq = ndimage.distance_transform_edt(states != OCCUPIED) ** 2  # exact squared distances (integers)
    ref = np.sqrt(np.minimum(sq, big)).astype(np.float32) * np.float32(0.4)
    ref[states != FREE] = 0.0
    assert np.array_equal(clearance_grid(states, 0.4), ref)


def test_ridge_mask_compares_in_float32_as_numpy_does():
    rng = np.random.default_rng(9)
    shape = (25, 20, 6)
    clear = (rng.integers(0, 12, shape) * 0.1).astype(np.float32)  # many ties with the thresholds
    local_max = clear + (rng.integers(0, 4, shape) * 0.1).astype(np.float32)
    half = (rng.integers(0, 14, shape) * 0.1).astype(np.float32)
    free = rng.random(shape) < 0.8
    for drop, min_clear, share in ((0.2, 0.3, 0.6), (0.1, 0.7, 0.7), (0.3, 0.0, 1.0)):
        ref = free & (clear >= local_max - drop) & (clear >= min_clear) & (clear >= share * half)
        assert np.array_equal(rk.ridge_mask(clear, free, local_max, half, drop, min_clear, share), ref)
