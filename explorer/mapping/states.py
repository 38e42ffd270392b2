"""The three states of a voxel of the occupancy map, defined once for every layer.

UNKNOWN: never observed (and every voxel of a block never touched); FREE: observed, log-odds below
the occupancy threshold; OCCUPIED: log-odds at or above it. State arrays are int8 holding these
values (`VoxelMap.states`, `dense_states`; the region grids).

Plain ints, not an enum: the compiled kernels read them as globals, which numba freezes into
constants when it compiles a kernel (an IntEnum member would be a typed enum value there, not the
int8 the state arrays hold). Numba's on-disk cache does not notice a change here: after changing a
value, delete the `__pycache__/*.nbi` / `*.nbc` files of explorer/.
"""

from __future__ import annotations

from typing import Final

UNKNOWN: Final = 0
FREE: Final = 1
OCCUPIED: Final = 2

__all__ = ["FREE", "OCCUPIED", "UNKNOWN"]
