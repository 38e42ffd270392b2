"""SurfaceMemory: which voxels ever held a sensor return, and the wall-skin share of a frontier."""

from types import SimpleNamespace

import numpy as np

from explorer.mapping import SurfaceMemory
from explorer.mapping.frontier_surface import SKIN_SHARE


def memory() -> SurfaceMemory:
    return SurfaceMemory(origin=np.zeros(3), shape=np.array([100, 50, 20]), resolution_m=0.2)


def test_returns_mark_their_voxels_and_nothing_else():
    mem = memory()
    mem.note_returns(np.array([[1.01, 1.01, 1.01], [15.9, 9.9, 3.9], [-1.0, 0.0, 0.0], [50.0, 1.0, 1.0]]))
    assert mem.held_return(np.array([[5, 5, 5], [79, 49, 19]])).all()
    assert not mem.held_return(np.array([[5, 5, 6], [0, 0, 0], [99, 49, 19], [-1, 0, 0], [500, 0, 0]])).any()


def test_memory_follows_the_returns_not_the_bounds():
    mem = memory()
    empty = mem.memory_bytes
    mem.note_returns(np.random.default_rng(0).uniform(0.0, 1.5, size=(5000, 3)))
    assert mem.memory_bytes == empty  # 8 blocks of 8^3 fit in the first pool
    mem.note_returns(np.array([[0.2 * i + 0.1, 1.1, 1.1] for i in range(100)]))  # voxel centres
    assert mem.held_return(np.array([[i, 5, 5] for i in range(100)])).all()


def test_skin_share_of_a_cluster():
    mem = memory()
    wall = np.array([[10, j, k] for j in range(10) for k in range(10)])
    hit = wall[: 80]
    mem.note_returns((hit + 0.5) * 0.2)
    skin = SimpleNamespace(voxels=wall)
    opening = SimpleNamespace(voxels=wall + np.array([20, 0, 0]))
    assert abs(mem.surface_share(skin) - 0.8) < 1e-9 and mem.is_skin(skin)
    assert mem.surface_share(opening) == 0.0 and not mem.is_skin(opening)
    assert SKIN_SHARE <= 0.8
    assert mem.surface_share(SimpleNamespace(voxels=np.zeros((0, 3)))) == 0.0
