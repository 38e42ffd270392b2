"""Per-ray random numbers for a scan, as windows of fixed tables instead of fresh draws.

A scan needs one normal number per ray (range noise) and, next to fog, dust or smoke, two uniform ones
(`apply_vision`): 32,760 rays each. Drawing them costs 0.4-0.5 ms a scan on the 2-core machine
(13-15 ns a number, numpy's fastest generators alike), as much as every other step of a scan but the
ray cast and the map insertion, 900 scans a problem-1 mission. A window of a table of 2**20 numbers
drawn once per process costs 2 microseconds.

What a scan gets is unchanged in kind: the numbers of one window are independent draws of the
distribution; the scan's own generator (seeded from the sensor seed and the scan number, as before)
draws where each window starts, uniformly over the table, so two scans share a number for the same
ray only when their offsets are equal (1 in a million). Offsets a few rays apart pair a number with a
different ray, a ray a degree or more away: no correlation the map can pick up.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

TABLE_SIZE = 1 << 20
_TABLE_SEED = 20261215


@lru_cache(maxsize=8)
def _table(kind: str, size: int) -> np.ndarray:
    """The read-only table of `size` float32 numbers of `kind` ("normal" or "uniform"), one per process."""
    gen = np.random.default_rng((_TABLE_SEED, 0 if kind == "normal" else 1, size))
    table = gen.standard_normal(size, dtype=np.float32) if kind == "normal" else gen.random(size, dtype=np.float32)
    table.flags.writeable = False
    return table


class WindowDraws:
    """The part of `numpy.random.Generator` a scan uses (`standard_normal`, `random`, float32), served
    as read-only windows of the process's tables at offsets drawn by `rng`.

    rng: the scan's generator (only its offsets come from it).
    """

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def standard_normal(self, n: int, dtype: type = np.float32) -> np.ndarray:
        """(n,) float32 standard normal numbers (read-only)."""
        return self._window("normal", n, dtype)

    def random(self, n: int, dtype: type = np.float32) -> np.ndarray:
        """(n,) float32 numbers uniform on [0, 1) (read-only)."""
        return self._window("uniform", n, dtype)

    def _window(self, kind: str, n: int, dtype: type) -> np.ndarray:
        if np.dtype(dtype) != np.float32:
            raise TypeError(f"WindowDraws serves float32 only, got {np.dtype(dtype)}")
        n = int(n)
        size = TABLE_SIZE
        while size < 4 * n:  # keep the offsets many: a table at least four windows long
            size *= 2
        start = int(self.rng.integers(0, size - n + 1))
        return _table(kind, size)[start:start + n]
