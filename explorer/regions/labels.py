"""The label grid of a segmentation, read at points and per label, and brought to the fine map.

A segmentation labels the coarse voxels of the known box (0: no region, 1..n: the regions of this
update; the tracker maps labels to region ids). These read it: the label at each of many points (or
the most common one nearby, for a point on a region's edge), each label's size, centroid, bounding
box and clearest voxel in one pass, and the coarse labels at the fine voxels of a window.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def labels_near(labels, cells, search, out):  # pragma: no cover - compiled
    """For each (m, 3) cell of `labels`, its label; where that is 0 and `search` > 0, the most common
    non-zero label within `search` cells (Chebyshev), else 0. Writes (m,) into `out`."""
    nx, ny, nz = labels.shape
    vals = np.empty((2 * search + 1) ** 3, np.int32)
    for i in range(cells.shape[0]):
        x, y, z = cells[i, 0], cells[i, 1], cells[i, 2]
        out[i] = 0
        if 0 <= x < nx and 0 <= y < ny and 0 <= z < nz and labels[x, y, z] > 0:
            out[i] = labels[x, y, z]
            continue
        m = 0
        for a in range(max(x - search, 0), min(x + search + 1, nx)):
            for b in range(max(y - search, 0), min(y + search + 1, ny)):
                for c in range(max(z - search, 0), min(z + search + 1, nz)):
                    if labels[a, b, c] > 0:
                        vals[m] = labels[a, b, c]
                        m += 1
        best, best_n = 0, 0
        for p in range(m):
            cnt = 0
            for q in range(m):
                if vals[q] == vals[p]:
                    cnt += 1
            if cnt > best_n or (cnt == best_n and vals[p] < best):
                best, best_n = vals[p], cnt
        out[i] = best


@numba.njit(cache=True)
def label_stats(labels, weights, clear, n):  # pragma: no cover - compiled
    """Per label 1..n of the (nx, ny, nz) `labels`: weighted count (n+1,), weighted index sums
    (n+1, 3), bounding box lo/hi (n+1, 3) int64 (hi exclusive) and the index of its largest `clear`
    value (n+1, 3) int64. One pass; labels above n are ignored."""
    cnt = np.zeros(n + 1)
    sums = np.zeros((n + 1, 3))
    lo = np.full((n + 1, 3), 1 << 40, np.int64)
    hi = np.zeros((n + 1, 3), np.int64)
    best = np.full(n + 1, -1.0)
    arg = np.zeros((n + 1, 3), np.int64)
    nx, ny, nz = labels.shape
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                v = labels[i, j, k]
                if v <= 0 or v > n:
                    continue
                w = weights[i, j, k]
                cnt[v] += w
                sums[v, 0] += w * i
                sums[v, 1] += w * j
                sums[v, 2] += w * k
                lo[v, 0] = min(lo[v, 0], i)
                lo[v, 1] = min(lo[v, 1], j)
                lo[v, 2] = min(lo[v, 2], k)
                hi[v, 0] = max(hi[v, 0], i + 1)
                hi[v, 1] = max(hi[v, 1], j + 1)
                hi[v, 2] = max(hi[v, 2], k + 1)
                if clear[i, j, k] > best[v]:
                    best[v] = clear[i, j, k]
                    arg[v, 0], arg[v, 1], arg[v, 2] = i, j, k
    return cnt, sums, lo, hi, arg


def upsample_labels(labels: np.ndarray, factor: int, win: tuple[slice, ...]) -> np.ndarray:
    """The coarse `labels` at the fine voxels of the window `win` (slices of the fine box)."""
    a = [w.start // factor for w in win]
    b = [(w.stop - 1) // factor + 1 for w in win]
    sub = labels[a[0]:b[0], a[1]:b[1], a[2]:b[2]]
    up = np.repeat(np.repeat(np.repeat(sub, factor, 0), factor, 1), factor, 2)
    return up[tuple(slice(w.start - x * factor, w.stop - x * factor) for w, x in zip(win, a, strict=True))]
