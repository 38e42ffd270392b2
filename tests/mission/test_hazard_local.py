"""Hazards stay where they were sensed: a flammable pocket in a side tunnel next to the start closes
that side tunnel and nothing else (on generated mines a pocket beside the start once tainted the whole
start region, and every region behind it was left)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from explorer.mapping import FREE

SIDEPOCKET = Path(__file__).parent / "scenes" / "sidepocket"

pytestmark = pytest.mark.slow


def test_a_pocket_in_a_side_tunnel_closes_that_tunnel_and_nothing_else(fly):
    mission, _ = fly(SIDEPOCKET, strategy="semantic")
    m = mission.metrics()
    assert m.end_reason == "explored" and m.returned_home and not m.entered_hazard
    assert m.coverage > 0.95
    far = np.array([[20.0, 0.0, 1.25], [30.0, 0.0, 1.25], [30.0, 10.0, 1.25]])  # the main tunnel, the branch
    assert np.all(mission.world.vmap.states_at(far) == FREE)
    graph = mission.world.graph
    flammable = [r for r in graph.regions.values() if r.gas == "flammable"]
    assert flammable, "the pocket was sensed"
    for region in flammable:  # the side tunnel, x = 3.5-6.5, y > 2
        assert 3.0 < region.centroid[0] < 7.0 and region.centroid[1] > 2.0, region
    assert graph.regions[graph.home_region].gas != "flammable"
