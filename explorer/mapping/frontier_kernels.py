"""The compiled half of the frontier tracker (frontiers.py; numba, cached on disk): which voxels of a
box are frontier voxels, the shape of a frontier cluster (its direction towards the unknown and its
spread across it), the side of a cluster's main axis each voxel lies on (to halve a cluster that is
too long), and the distance from a voxel to the nearest voxel in a given state (a cluster's distance
to the walls). Storage layout: blocks.py."""

from __future__ import annotations

import numpy as np
from numba import njit

from explorer.mapping.blocks import BLOCK_SHIFT, _local
from explorer.mapping.states import UNKNOWN


@njit(cache=True)
def _frontier_indices_kernel(st, lo, free, unknown):  # pragma: no cover - compiled
    """(k, 3) int64 indices lo + (i, j, l) of the inner voxels of the padded state box `st` (int8, one
    voxel of padding on each side) that are `free` with an `unknown` 6-neighbour, in C order (as
    np.argwhere gives them): one pass instead of six shifted boolean copies of the box."""
    a, b, c = st.shape[0] - 2, st.shape[1] - 2, st.shape[2] - 2
    found = np.empty(max(a * b * c, 0), np.int64)
    k = 0
    for i in range(1, a + 1):
        for j in range(1, b + 1):
            for m in range(1, c + 1):
                if st[i, j, m] == free and (
                    st[i - 1, j, m] == unknown or st[i + 1, j, m] == unknown or st[i, j - 1, m] == unknown
                    or st[i, j + 1, m] == unknown or st[i, j, m - 1] == unknown or st[i, j, m + 1] == unknown
                ):
                    found[k] = ((i - 1) * b + (j - 1)) * c + (m - 1)
                    k += 1
    out = np.empty((k, 3), np.int64)
    for n in range(k):
        f = found[n]
        out[n, 0] = f // (b * c) + lo[0]
        out[n, 1] = (f // c) % b + lo[1]
        out[n, 2] = f % c + lo[2]
    return out


@njit(cache=True)
def describe_cluster_kernel(voxels, shape, btab, state):
    """The shape of a frontier cluster in one pass. voxels (k, 3) int64 indices. Returns (13,) float64:
    [0:3] mean of the offsets to unknown 6-neighbours inside the grid (towards the unknown), [3:6] mean
    voxel index, [6:9] eigenvalues (ascending) of the covariance projected on the plane perpendicular
    to the direction, [9:12] the direction (unit; the covariance's least axis when the offsets cancel),
    [12] 1 when the direction came from the offsets."""
    k = voxels.shape[0]
    out = np.zeros(13, np.float64)
    push = np.zeros(3, np.int64)
    mean = np.zeros(3, np.float64)
    for i in range(k):
        x, y, z = voxels[i, 0], voxels[i, 1], voxels[i, 2]
        mean[0] += x
        mean[1] += y
        mean[2] += z
        for d in range(6):
            ax = d >> 1
            sgn = 1 if (d & 1) == 0 else -1
            n0 = x + sgn if ax == 0 else x
            n1 = y + sgn if ax == 1 else y
            n2 = z + sgn if ax == 2 else z
            if n0 < 0 or n1 < 0 or n2 < 0 or n0 >= shape[0] or n1 >= shape[1] or n2 >= shape[2]:
                continue
            b = btab[n0 >> BLOCK_SHIFT, n1 >> BLOCK_SHIFT, n2 >> BLOCK_SHIFT]
            s = UNKNOWN if b < 0 else state[b, _local(n0, n1, n2)]
            if s == UNKNOWN:
                push[ax] += sgn
    for j in range(3):
        mean[j] /= k
    cov = np.zeros((3, 3), np.float64)
    for i in range(k):
        c0, c1, c2 = voxels[i, 0] - mean[0], voxels[i, 1] - mean[1], voxels[i, 2] - mean[2]
        cov[0, 0] += c0 * c0
        cov[0, 1] += c0 * c1
        cov[0, 2] += c0 * c2
        cov[1, 1] += c1 * c1
        cov[1, 2] += c1 * c2
        cov[2, 2] += c2 * c2
    cov[1, 0], cov[2, 0], cov[2, 1] = cov[0, 1], cov[0, 2], cov[1, 2]
    cov /= k
    p = push.astype(np.float64) / k
    norm = np.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
    if norm > 1e-9:
        direction = p / norm
        out[12] = 1.0
    else:
        _, vecs = np.linalg.eigh(cov)
        direction = vecs[:, 0].copy()
    proj = np.eye(3) - np.outer(direction, direction)
    evals = np.linalg.eigvalsh(proj @ cov @ proj)
    out[0:3] = p
    out[3:6] = mean
    out[6:9] = evals
    out[9:12] = direction
    return out


@njit(cache=True)
def split_side_kernel(voxels):
    """For halving a cluster along its main PCA axis: (k,) bool, the voxels on the positive side of the
    plane through the mean perpendicular to the covariance's largest axis."""
    k = voxels.shape[0]
    mean = np.zeros(3, np.float64)
    for i in range(k):
        for j in range(3):
            mean[j] += voxels[i, j]
    mean /= k
    cov = np.zeros((3, 3), np.float64)
    for i in range(k):
        for a in range(3):
            ca = voxels[i, a] - mean[a]
            for b in range(3):
                cov[a, b] += ca * (voxels[i, b] - mean[b])
    _, vecs = np.linalg.eigh(cov)
    side = np.empty(k, np.bool_)
    for i in range(k):
        t = 0.0
        for j in range(3):
            t += (voxels[i, j] - mean[j]) * vecs[j, 2]
        side[i] = t >= 0.0
    return side


@njit(cache=True)
def nearest_state_distance(center, radius, shape, btab, state, target):
    """Distance in voxels from voxel `center` (3,) to the nearest voxel in state `target` within the cube
    of half-size `radius`; radius + 1 when there is none. Unallocated blocks hold no such voxel unless
    target is UNKNOWN."""
    best = (radius + 1.0) ** 2
    for ix in range(max(0, center[0] - radius), min(shape[0], center[0] + radius + 1)):
        for iy in range(max(0, center[1] - radius), min(shape[1], center[1] + radius + 1)):
            for iz in range(max(0, center[2] - radius), min(shape[2], center[2] + radius + 1)):
                b = btab[ix >> BLOCK_SHIFT, iy >> BLOCK_SHIFT, iz >> BLOCK_SHIFT]
                s = UNKNOWN if b < 0 else state[b, _local(ix, iy, iz)]
                if s == target:
                    d = (ix - center[0]) ** 2 + (iy - center[1]) ** 2 + (iz - center[2]) ** 2
                    if d < best:
                        best = d
    return np.sqrt(best)
