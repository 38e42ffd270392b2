"""The random mine generator: deterministic, connected, and holding what its size asks for."""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from explorer.errors import UserError
from explorer.scene import load_scene
from explorer.scene.generator import SIZES, generate_scene, write_scene
from explorer.sim.ground_truth import compute_ground_truth


def graph_of(data: dict) -> nx.MultiGraph:
    g = nx.MultiGraph()
    g.add_nodes_from(data["network"]["nodes"])
    g.add_edges_from((t["from"], t["to"], {"width": t["width"]}) for t in data["network"]["tunnels"])
    return g


def test_same_seed_same_scene_other_seed_other_scene() -> None:
    assert generate_scene(4, "small") == generate_scene(4, "small")
    assert generate_scene(4, "small") != generate_scene(5, "small")


@pytest.mark.parametrize("size", list(SIZES))
def test_connected_and_holds_the_features(size: str) -> None:
    data = generate_scene(11, size)
    g = graph_of(data)
    assert nx.is_connected(g)
    length = sum(np.linalg.norm(np.subtract(data["network"]["nodes"][t["from"]], data["network"]["nodes"][t["to"]]))
                 for t in data["network"]["tunnels"] if t["width"] >= 1.0)
    target, loops, chambers, narrow, hazards = SIZES[size]
    assert target * 0.9 <= length <= target * 1.4
    assert len(nx.cycle_basis(nx.Graph(g))) >= loops
    assert len(data["network"]["chambers"]) >= 1
    assert sum(t["width"] < 0.6 for t in data["network"]["tunnels"]) >= 1
    assert len(data["hazards"]) >= min(hazards, 2)
    assert any(h.get("gas") == "flammable" for h in data["hazards"])


def test_written_scene_loads_and_its_hazards_spare_the_start(tmp_path: Path) -> None:
    path = write_scene(generate_scene(2, "small"), tmp_path / "gen")
    scene = load_scene(path)
    gt = compute_ground_truth(scene)
    assert gt.reachable_free_volume_m3 > 500
    assert 0 < gt.feasible_free_volume_m3 < gt.reachable_free_volume_m3
    assert gt.is_feasible_at(scene.start[None])[0]


def test_unknown_size() -> None:
    with pytest.raises(UserError, match="unknown size"):
        generate_scene(1, "huge")
