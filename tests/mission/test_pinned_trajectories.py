"""The pinned missions fly as they were recorded, bit for bit (see pinned_missions.py): a change to the
code that is not meant to change how the drone flies must leave every one of them as it was."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pinned_missions import PINNED, PINNED_DIR, PinnedMission, fly_pinned

pytestmark = pytest.mark.slow


def first_difference(flown: np.ndarray, pinned: np.ndarray) -> str:
    """Where two trajectories (k, 4: t, x, y, z) part, in words."""
    n = min(len(flown), len(pinned))
    differ = np.flatnonzero(np.any(flown[:n] != pinned[:n], axis=1))
    if not len(differ):
        return f"the same {n} poses, then {len(flown)} flown against {len(pinned)} pinned"
    i = int(differ[0])
    return f"pose {i} of {len(pinned)}: flown {flown[i].tolist()}, pinned {pinned[i].tolist()}"


@pytest.mark.parametrize("pin", PINNED, ids=lambda p: p.name)
def test_the_pinned_mission_flies_as_recorded(pin: PinnedMission, tmp_path_factory) -> None:
    pinned_trajectory = np.load(PINNED_DIR / f"{pin.name}.npy")
    pinned = json.loads((PINNED_DIR / f"{pin.name}.json").read_text())
    flown = fly_pinned(pin, tmp_path_factory.getbasetemp())
    trajectory = flown.pop("trajectory")
    assert np.array_equal(trajectory, pinned_trajectory), first_difference(trajectory, pinned_trajectory)
    assert flown == pinned
