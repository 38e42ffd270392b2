"""The exact squared distance transform (explorer/mapping/edt.py) against scipy's."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from explorer.mapping import squared_edt_kernel


def test_squared_edt_kernel_equals_scipy_below_the_cap():
    """The compiled transform (runs of free voxels only, lines without free voxels skipped) equals scipy's
    exact EDT wherever the distance is under the cap (both see only the obstacles inside the array)."""
    rng = np.random.default_rng(5)
    for density in (0.5, 0.9, 0.98):
        free = rng.random((23, 17, 11)) < density
        free[:, :, :2] = False
        free[5:9] = True  # long runs
        big = 36.0
        got = squared_edt_kernel(free, big)
        want = ndimage.distance_transform_edt(free) ** 2  # obstacles inside the array only
        close = want < big
        assert np.allclose(got[close], want[close])
        assert np.all(got[~close] >= big - 1e-9)
