"""Compiled fast paths of the region segmentation: each gives exactly (to the bit) what the numpy /
scipy expression named in its docstring gives, in one or a few compiled passes over the grid
(tests/regions/test_segment_kernels.py checks each against that expression). Grids are (nx, ny, nz)."""

from __future__ import annotations

import numba
import numpy as np
from scipy import ndimage


def interface_faces(labels: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every face between two different non-zero labels of `labels` ((nx, ny, nz) int32): midpoints
    (m, 3) float64 voxel coordinates, lower and higher label (m,) int32, axis by axis and in each
    axis in the order `np.argwhere` walks `np.moveaxis(labels, axis, 0)` (what `_interfaces` of the
    segmentation grouped before it was compiled; the order decides ties downstream)."""
    labels = np.ascontiguousarray(labels, np.int32)
    n = _faces_nb(labels, np.zeros((0, 3)), np.zeros(0, np.int32), np.zeros(0, np.int32), False)
    pos, lo, hi = np.empty((n, 3)), np.empty(n, np.int32), np.empty(n, np.int32)
    _faces_nb(labels, pos, lo, hi, True)
    return pos, lo, hi


@numba.njit(cache=True)
def _faces_nb(labels, pos, lo, hi, fill):  # pragma: no cover - compiled
    nx, ny, nz = labels.shape
    m = 0
    for axis in range(3):
        n0, n1, n2 = (nx - 1, ny, nz) if axis == 0 else ((ny - 1, nx, nz) if axis == 1 else (nz - 1, nx, ny))
        for p in range(max(n0, 0)):
            for q in range(n1):
                for r in range(n2):
                    if axis == 0:
                        i, j, k = p, q, r
                    elif axis == 1:
                        i, j, k = q, p, r
                    else:
                        i, j, k = q, r, p
                    a = labels[i, j, k]
                    if a <= 0:
                        continue
                    if axis == 0:
                        b = labels[i + 1, j, k]
                    elif axis == 1:
                        b = labels[i, j + 1, k]
                    else:
                        b = labels[i, j, k + 1]
                    if b <= 0 or a == b:
                        continue
                    if fill:
                        pos[m, 0], pos[m, 1], pos[m, 2] = i, j, k
                        pos[m, axis] += 0.5
                        lo[m] = min(a, b)
                        hi[m] = max(a, b)
                    m += 1
    return m


def box_max_filter(values: np.ndarray, radius: int, cval: float = 0.0) -> np.ndarray:
    """`ndimage.maximum_filter(values, size=2 * radius + 1, mode="constant", cval=cval)` of a 3D float
    grid, as three compiled van Herk / Gil-Werman passes (about three comparisons a voxel whatever
    the window; a max is exact, so the result is the same to the bit)."""
    a = np.ascontiguousarray(values)
    if radius <= 0 or a.size == 0:
        return a.copy()
    b = np.empty_like(a)
    buf = np.empty((3, max(a.shape) + 4 * radius + 2), a.dtype)
    _max_pass_nb(a, b, 0, radius, a.dtype.type(cval), buf)
    c = np.empty_like(a)
    _max_pass_nb(b, c, 1, radius, a.dtype.type(cval), buf)
    _max_pass_nb(c, b, 2, radius, a.dtype.type(cval), buf)
    return b


@numba.njit(cache=True)
def _max_pass_nb(src, dst, axis, r, cval, buf):  # pragma: no cover - compiled
    n0, n1, n2 = src.shape
    n = src.shape[axis]
    w = 2 * r + 1
    m = n + 2 * r  # the line padded with r cval each side
    m_pad = (m + w - 1) // w * w
    line, g, h = buf[0], buf[1], buf[2]
    for p in range(n0 if axis != 0 else 1):
        for q in range(n1 if axis != 1 else 1):
            for s in range(n2 if axis != 2 else 1):
                for t in range(m_pad):
                    line[t] = cval
                for t in range(n):
                    line[t + r] = line_at(src, axis, p, q, s, t)
                for b0 in range(0, m_pad, w):  # block-wise running maxima from the left and the right
                    g[b0] = line[b0]
                    for t in range(b0 + 1, b0 + w):
                        g[t] = max(g[t - 1], line[t])
                    h[b0 + w - 1] = line[b0 + w - 1]
                    for t in range(b0 + w - 2, b0 - 1, -1):
                        h[t] = max(h[t + 1], line[t])
                for t in range(n):  # window [t, t + 2r] of the padded line
                    line_set(dst, axis, p, q, s, t, max(h[t], g[t + 2 * r]))


@numba.njit(cache=True, inline="always")
def line_at(src, axis, p, q, s, t):  # pragma: no cover - compiled
    """Element t of the line along `axis` through (p, q, s) of a 3D array (the axis' own index unused)."""
    if axis == 0:
        return src[t, q, s]
    if axis == 1:
        return src[p, t, s]
    return src[p, q, t]


@numba.njit(cache=True, inline="always")
def line_set(dst, axis, p, q, s, t, v):  # pragma: no cover - compiled
    """Set element t of the line along `axis` through (p, q, s) (see `line_at`) to `v`."""
    if axis == 0:
        dst[t, q, s] = v
    elif axis == 1:
        dst[p, t, s] = v
    else:
        dst[p, q, t] = v


def count_labels(labels: np.ndarray, n: int) -> np.ndarray:
    """`np.bincount(labels.ravel(), minlength=n + 1)` for a label grid of values 0..n ((n+1,) int64),
    in one compiled pass without the int64 copy bincount makes."""
    out = np.zeros(n + 1, np.int64)
    if _count_nb(np.ascontiguousarray(labels).ravel(), out):
        return np.bincount(labels.ravel(), minlength=n + 1)  # a value outside 0..n
    return out


@numba.njit(cache=True)
def _count_nb(flat, out):  # pragma: no cover - compiled
    n = out.shape[0]
    for i in range(flat.shape[0]):
        v = flat[i]
        if v < 0 or v >= n:
            return True
        out[v] += 1
    return False


def mask_box(mask: np.ndarray, grow: int = 0) -> tuple[slice, ...] | None:
    """Index slices of the bounding box of the True voxels of `mask`, grown by `grow` voxels (clipped
    to the grid); None when `mask` holds none."""
    axes = [np.flatnonzero(mask.any(axis=tuple(a for a in range(mask.ndim) if a != k))) for k in range(mask.ndim)]
    if any(len(a) == 0 for a in axes):
        return None
    return tuple(slice(max(int(a[0]) - grow, 0), min(int(a[-1]) + 1 + grow, n))
                 for a, n in zip(axes, mask.shape, strict=True))


def dilate_cropped(seed: np.ndarray, iterations: int, mask: np.ndarray) -> np.ndarray:
    """`ndimage.binary_dilation(seed, iterations=iterations, mask=mask)` (face neighbours) computed on
    the bounding box of `seed` grown by `iterations` only: nothing further can be reached."""
    box = mask_box(seed, iterations)
    out = np.zeros(seed.shape, bool)
    if box is None:
        return out
    out[box] = ndimage.binary_dilation(seed[box], iterations=iterations, mask=mask[box])
    return out


def wide_near(strict: np.ndarray, radius: int) -> np.ndarray:
    """(nx, ny, nz) bool: within `radius` voxels (Chebyshev) of a voxel whose six face neighbours and
    itself are all `strict` (the grid's outside counts as strict): `ndimage.maximum_filter(
    ndimage.binary_erosion(strict, 6-connected, border_value=1), size=2 * radius + 1, cval=False)`,
    as three compiled running-window passes."""
    strict = np.ascontiguousarray(strict, np.bool_)
    wide = np.empty(strict.shape, np.bool_)
    _erode6_nb(strict, wide)
    a = np.empty(strict.shape, np.bool_)
    _any_window_nb(wide, a, 0, radius)
    _any_window_nb(a, wide, 1, radius)
    _any_window_nb(wide, a, 2, radius)
    return a


@numba.njit(cache=True)
def _erode6_nb(strict, out):  # pragma: no cover - compiled
    nx, ny, nz = strict.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                out[i, j, k] = (strict[i, j, k] and (i == 0 or strict[i - 1, j, k])
                                and (i == nx - 1 or strict[i + 1, j, k]) and (j == 0 or strict[i, j - 1, k])
                                and (j == ny - 1 or strict[i, j + 1, k]) and (k == 0 or strict[i, j, k - 1])
                                and (k == nz - 1 or strict[i, j, k + 1]))


@numba.njit(cache=True)
def _any_window_nb(src, dst, axis, r):  # pragma: no cover - compiled
    """dst[..] = any of src within r along `axis` (outside the grid: False)."""
    n0, n1, n2 = src.shape
    n = src.shape[axis]
    nxt = np.empty(n, np.int64)  # index of the next True at or after t
    for p in range(n0 if axis != 0 else 1):
        for q in range(n1 if axis != 1 else 1):
            for s in range(n2 if axis != 2 else 1):
                nt = 1 << 30
                for t in range(n - 1, -1, -1):
                    if line_at(src, axis, p, q, s, t):
                        nt = t
                    nxt[t] = nt
                last = -(1 << 30)  # index of the last True seen along the line
                for t in range(n):
                    if line_at(src, axis, p, q, s, t):
                        last = t
                    line_set(dst, axis, p, q, s, t, t - last <= r or nxt[t] - t <= r)


def ridge_mask(clear: np.ndarray, free: np.ndarray, local_max: np.ndarray, half: np.ndarray, drop: float,
               min_clear: float, share: float) -> np.ndarray:
    """`free & (clear >= local_max - drop) & (clear >= min_clear) & (clear >= share * half)` for float32
    grids and Python float scalars, in float32 as numpy evaluates it (the scalars are cast to float32
    first), one compiled pass."""
    out = np.empty(clear.shape, np.bool_)
    _ridge_nb(np.ascontiguousarray(clear, np.float32).ravel(), np.ascontiguousarray(free).ravel(),
              np.ascontiguousarray(local_max, np.float32).ravel(), np.ascontiguousarray(half, np.float32).ravel(),
              np.float32(drop), np.float32(min_clear), np.float32(share), out.ravel())
    return out


@numba.njit(cache=True)
def _ridge_nb(clear, free, local_max, half, drop, min_clear, share, out):  # pragma: no cover - compiled
    for i in range(clear.shape[0]):
        c = clear[i]
        out[i] = (free[i] and c >= np.float32(local_max[i] - drop) and c >= min_clear
                  and c >= np.float32(share * half[i]))
