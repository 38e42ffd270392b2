"""Synthetic occupancy grids and a minimal map for the region tests (no test functions here).

A grid is carved like a real map looks after scanning: free space inside the tunnels, a one-voxel
occupied skin on the walls, unknown rock behind it and unknown wherever the sensor has not looked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from explorer.mapping import FREE, OCCUPIED, UNKNOWN


def carve(shape_m: tuple[float, float, float], resolution_m: float,
          boxes: list[tuple[tuple[float, float, float], tuple[float, float, float]]],
          unknown_boxes: tuple = ()) -> np.ndarray:
    """(nx, ny, nz) int8 states: the union of the axis-aligned `boxes` ((lo, hi) metres) is free, the
    voxels touching it are occupied, the rest unknown; `unknown_boxes` are then reset to unknown
    (space not yet seen) and keep no wall skin."""
    n = np.ceil(np.asarray(shape_m) / resolution_m).astype(int)
    centres = [(np.arange(k) + 0.5) * resolution_m for k in n]
    free = np.zeros(n, bool)
    for lo, hi in boxes:
        sl = tuple(slice(np.searchsorted(c, a), np.searchsorted(c, b)) for c, a, b in zip(centres, lo, hi,
                                                                                         strict=True))
        free[sl] = True
    states = np.full(n, UNKNOWN, np.int8)
    skin = ndimage.binary_dilation(free, structure=np.ones((3, 3, 3), bool)) & ~free
    states[skin] = OCCUPIED
    states[free] = FREE
    for lo, hi in unknown_boxes:
        sl = tuple(slice(np.searchsorted(c, a), np.searchsorted(c, b)) for c, a, b in zip(centres, lo, hi,
                                                                                         strict=True))
        states[sl] = UNKNOWN
    return states


def tunnel_x(x0: float, x1: float, yc: float, w: float, h: float = 3.0, z0: float = 1.0):
    return (x0, yc - w / 2, z0), (x1, yc + w / 2, z0 + h)


def tunnel_y(y0: float, y1: float, xc: float, w: float, h: float = 3.0, z0: float = 1.0):
    return (xc - w / 2, y0, z0), (xc + w / 2, y1, z0 + h)


@dataclass
class Cluster:
    """Stands in for mapping's FrontierCluster (same fields the region tracker reads)."""

    id: int
    voxels: np.ndarray
    centroid: np.ndarray
    size: int


def frontier_clusters(states: np.ndarray, resolution_m: float, min_voxels: int = 10) -> list[Cluster]:
    """Free voxels next to unknown ones, grouped into 26-connected clusters."""
    unknown = states == UNKNOWN
    near = ndimage.binary_dilation(unknown, structure=ndimage.generate_binary_structure(3, 1))
    front = (states == FREE) & near
    lab, n = ndimage.label(front, structure=np.ones((3, 3, 3), bool))
    out = []
    for k in range(1, n + 1):
        vox = np.argwhere(lab == k)
        if len(vox) >= min_voxels:
            out.append(Cluster(k, vox, (vox.mean(axis=0) + 0.5) * resolution_m, len(vox)))
    return out


class GridMap:
    """The part of the VoxelMap contract the region tracker uses, over a fixed dense grid at origin 0."""

    def __init__(self, states: np.ndarray, resolution_m: float):
        self.states_grid = states
        self.resolution_m = resolution_m
        self.origin = np.zeros(3)
        self.shape = np.asarray(states.shape)

    def world_to_index(self, points):
        idx = np.floor((np.atleast_2d(points) - self.origin) / self.resolution_m).astype(np.int64)
        ok = np.all((idx >= 0) & (idx < self.shape), axis=1)
        return idx, ok

    def index_to_world(self, idx):
        return (np.asarray(idx) + 0.5) * self.resolution_m + self.origin

    def known_index_box(self):
        known = np.argwhere(self.states_grid != UNKNOWN)
        return known.min(axis=0), known.max(axis=0)

    def dense_states(self, lo, hi):
        lo = np.maximum(lo, 0)
        hi = np.minimum(hi, self.shape - 1)
        return self.states_grid[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1, lo[2]:hi[2] + 1].copy()

    def states_at(self, points):
        idx, ok = self.world_to_index(points)
        out = np.full(len(idx), OCCUPIED, np.int8)
        out[ok] = self.states_grid[tuple(idx[ok].T)]
        return out


__all__ = ["FREE", "Cluster", "GridMap", "carve", "frontier_clusters", "tunnel_x", "tunnel_y"]
