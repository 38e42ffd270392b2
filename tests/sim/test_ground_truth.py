"""Ground truth: known volumes of boxes and tunnels, hazards and narrow passages make space infeasible."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from explorer.scene import Hazard, load_scene, scene_from_mesh
from explorer.scene.model import Box
from explorer.sim.ground_truth import compute_ground_truth


def box_scene(extents, offset=(0.0, 0.0, 0.0), pad=0.0, hazards=()):
    ext, off = np.asarray(extents, float), np.asarray(offset, float)
    mesh = trimesh.creation.box(extents=ext)
    mesh.apply_translation(ext / 2 + off)
    return scene_from_mesh("box", mesh.vertices, mesh.faces, ext / 2 + off, bounds_min=off - pad,
                           bounds_max=off + ext + pad, hazards=hazards)


@pytest.mark.parametrize(("extents", "offset", "pad"), [
    ((10, 6, 3), (0, 0, 0), 0.0),
    ((7.33, 4.1, 2.57), (0.05, 0.13, 0.07), 0.05),
    ((5.11, 3.37, 2.23), (0, 0, 0), 0.5),
])
def test_closed_box_gives_its_volume_within_two_percent(extents, offset, pad) -> None:
    gt = compute_ground_truth(box_scene(extents, offset, pad))
    volume = float(np.prod(extents))
    assert gt.reachable_free_volume_m3 == pytest.approx(volume, rel=0.02)
    assert gt.feasible_free_volume_m3 == pytest.approx(gt.reachable_free_volume_m3)
    assert gt.interior_volume_m3 == pytest.approx(volume, rel=0.02)


def test_corridor_volume_is_its_tunnel_box() -> None:
    # 2.5 x 2.5 tunnel from x = 0 (portal) to 15 + 1.25 (dead end), no roughness
    gt = compute_ground_truth(load_scene("corridor"))
    assert gt.reachable_free_volume_m3 == pytest.approx(16.25 * 2.5 * 2.5, rel=0.02)


def test_hazard_box_makes_its_part_infeasible() -> None:
    hazard = Hazard("gas", Box(np.array([6.0, -1.0, -1.0]), np.array([11.0, 7.0, 4.0])), gas="flammable")
    gt = compute_ground_truth(box_scene((10, 6, 3), hazards=(hazard,)))
    assert gt.feasible_free_volume_m3 == pytest.approx(6 * 6 * 3, rel=0.03)
    assert gt.reachable_free_volume_m3 == pytest.approx(180, rel=0.02)
    assert gt.is_feasible_at(np.array([[3.0, 3.0, 1.5], [8.0, 3.0, 1.5], [50, 0, 0]])).tolist() == [
        True, False, False]
    assert gt.in_hazard_or_infeasible(np.array([[3.0, 3.0, 1.5], [8.0, 3.0, 1.5]])).tolist() == [False, True]


def test_not_flammable_gas_does_not_block() -> None:
    hazard = Hazard("air", Box(np.array([6.0, -1.0, -1.0]), np.array([11.0, 7.0, 4.0])), gas="notFlammable")
    gt = compute_ground_truth(box_scene((10, 6, 3), hazards=(hazard,)))
    assert gt.feasible_free_volume_m3 == pytest.approx(gt.reachable_free_volume_m3)


def test_mine_volumes_hazards_and_narrow_passage() -> None:
    scene = load_scene("mine")
    gt = compute_ground_truth(scene)
    assert 1000 <= gt.reachable_free_volume_m3 <= 1500
    assert gt.feasible_free_volume_m3 < gt.reachable_free_volume_m3 - 150
    # the gas branch is reachable but not feasible; the main tunnel and the chamber are feasible
    assert gt.is_reachable_at(np.array([[12.0, -10.0, 1.3]]))[0]
    assert not gt.is_feasible_at(np.array([[12.0, -10.0, 1.3]]))[0]
    assert gt.is_feasible_at(np.array([[20.0, 0.0, 1.3], [30.0, 16.0, 2.0], [3, 0, 1.3]])).all()
    # beyond the 0.5 m passage: inside the mine, not reachable, infeasible
    beyond = np.array([[44.0, 16.6, 1.3]])
    assert gt.interior[tuple(np.floor((beyond[0] - gt.origin) / gt.resolution_m).astype(int))]
    assert not gt.is_reachable_at(beyond)[0] and gt.in_hazard_or_infeasible(beyond)[0]
    # rock is neither
    assert not gt.in_hazard_or_infeasible(np.array([[20.0, 8.0, 1.3]]))[0]


def test_cached_per_scene() -> None:
    scene = load_scene("tjunction")
    assert compute_ground_truth(scene) is compute_ground_truth(scene)
    assert compute_ground_truth(scene, 0.25) is not compute_ground_truth(scene)
