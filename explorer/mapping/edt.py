"""The exact squared Euclidean distance transform (Felzenszwalb-Huttenlocher, separable; numba, cached
on disk) of a dense 3D bool grid: what the map's clearance (clearance.py) and the region code's
clearance and opening widths (explorer/regions/) are computed from.

The passes follow the free voxels, not the grid: lines without a free voxel are skipped, and each
run of free voxels is solved with only its bounding obstacles, with the same result as the
whole-line transform.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _envelope_1d(f, n, out, v, z):
    """Felzenszwalb-Huttenlocher 1D squared distance transform of f[:n] into out[:n] (unit spacing)."""
    k = 0
    v[0] = 0
    z[0] = -1e20
    z[1] = 1e20
    for q in range(1, n):
        s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        while s <= z[k]:
            k -= 1
            s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        k += 1
        v[k] = q
        z[k] = s
        z[k + 1] = 1e20
    k = 0
    for q in range(n):
        while z[k + 1] < q:
            k += 1
        d = q - v[k]
        out[q] = d * d + f[v[k]]


@njit(cache=True)
def _edt_pass_z(free, big, out):
    """Squared 1D distance along z to the nearest obstacle (two sweeps), saturating at `big`; lines
    without a free voxel are zero-filled without the sweeps."""
    nx, ny, nz = free.shape
    for i in range(nx):
        for j in range(ny):
            any_free = False
            for k in range(nz):
                if free[i, j, k]:
                    any_free = True
                    break
            if not any_free:
                for k in range(nz):
                    out[i, j, k] = 0.0
                continue
            d = big
            for k in range(nz):
                d = min(d + 1.0, big) if free[i, j, k] else 0.0
                out[i, j, k] = d
            d = big
            for k in range(nz - 1, -1, -1):
                d = min(d + 1.0, big) if free[i, j, k] else 0.0
                e = min(d, out[i, j, k])
                out[i, j, k] = e * e if e < big else big


@njit(cache=True)
def _edt_line(line, n, f, g, v, z):
    """Lower envelope of parabolas along one line (a 1D view of `out`), in place, run by run: a zero is
    an obstacle voxel, and no parabola beyond an obstacle can beat the obstacle's own ((q-p)^2 + f[p] >=
    (q-r)^2 for an obstacle r between q and p), so each run of non-zero values is solved with only its
    bounding zeros. The result equals the whole-line transform exactly; the cost follows the free
    voxels, not the window."""
    q = 0
    while q < n:
        if line[q] == 0.0:
            q += 1
            continue
        s = q
        while q < n and line[q] != 0.0:
            q += 1
        a0 = s - 1 if s > 0 else s
        b0 = q + 1 if q < n else q
        m = b0 - a0
        for t in range(m):
            f[t] = line[a0 + t]
        _envelope_1d(f, m, g, v, z)
        for t in range(s - a0, q - a0):
            line[a0 + t] = g[t]


@njit(cache=True)
def _free_extents(free):
    """Per line along y ((nx, nz)) and along x ((ny, nz)): the first and last free index (lo > hi when
    the line has none), in one contiguous pass, so the strided passes touch only lines and spans that
    hold free voxels."""
    nx, ny, nz = free.shape
    ylo = np.full((nx, nz), ny, np.int64)
    yhi = np.full((nx, nz), -1, np.int64)
    xlo = np.full((ny, nz), nx, np.int64)
    xhi = np.full((ny, nz), -1, np.int64)
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if free[i, j, k]:
                    if j < ylo[i, k]:
                        ylo[i, k] = j
                    if j > yhi[i, k]:
                        yhi[i, k] = j
                    if i < xlo[j, k]:
                        xlo[j, k] = i
                    if i > xhi[j, k]:
                        xhi[j, k] = i
    return ylo, yhi, xlo, xhi


@njit(cache=True)
def _edt_pass(out, axis, lo, hi, f, g, v, z):
    """Lower envelope of parabolas along axis 0 or 1 of `out`, in place, over the runs of free voxels;
    lo/hi: the free span of each line (outside it everything is an obstacle and stays 0)."""
    nx, ny, nz = out.shape
    n_line = nx if axis == 0 else ny
    n_a = ny if axis == 0 else nx
    for a in range(n_a):
        for k in range(nz):
            if hi[a, k] < lo[a, k]:
                continue
            s = max(lo[a, k] - 1, 0)
            e = min(hi[a, k] + 2, n_line)
            if axis == 1:
                _edt_line(out[a, s:e, k], e - s, f, g, v, z)
            else:
                _edt_line(out[s:e, a, k], e - s, f, g, v, z)


@njit(cache=True)
def squared_edt_kernel(free, big):
    """Exact squared Euclidean distance (voxel units) from each True voxel of the 3D bool array `free`
    to the nearest False voxel (Felzenszwalb-Huttenlocher, separable). Values at or above `big` (pass
    more than the squared cap) mean "no obstacle that close"; below it they are exact."""
    nx, ny, nz = free.shape
    out = np.empty((nx, ny, nz), np.float64)
    m = max(nx, ny, nz) + 2
    f = np.empty(m, np.float64)
    g = np.empty(m, np.float64)
    v = np.empty(m, np.int64)
    z = np.empty(m + 1, np.float64)
    ylo, yhi, xlo, xhi = _free_extents(free)
    _edt_pass_z(free, big, out)
    _edt_pass(out, 1, ylo, yhi, f, g, v, z)
    _edt_pass(out, 0, xlo, xhi, f, g, v, z)
    return out
