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


def test_the_flight_clearance_is_the_planners() -> None:
    from explorer.mapping import VoxelMap
    from explorer.planning.validity import ValidityChecker
    from explorer.sim.ground_truth import flight_clearance_m

    vmap = VoxelMap(np.zeros(3), np.full(3, 4.0))
    checker = ValidityChecker(vmap, 0.3)
    assert flight_clearance_m(0.3, vmap.resolution_m) == pytest.approx(checker.required_clearance_m, abs=2e-3)


def room_with_slot(slot_width: float) -> trimesh.Trimesh:
    """A closed 6 x 4 x 2.5 m room with a 3 m deep slot `slot_width` wide and 2.5 m tall off one side."""
    room = trimesh.creation.box(extents=(6, 4, 2.5))
    room.apply_translation((3, 2, 1.25))
    slot = trimesh.creation.box(extents=(3.2, slot_width, 2.5))
    slot.apply_translation((7.4, 2, 1.25))
    return room.union(slot)


def independent_feasible_m3(mesh: trimesh.Trimesh, start: np.ndarray, clearance_m: float, res: float = 0.1) -> float:
    """The swept flyable volume counted another way: inside by ray parity (trimesh), wall distance by an
    exact Euclidean distance transform, centres flooded from the start, swept by an exact ball."""
    from scipy import ndimage

    lo, hi = mesh.bounds[0] - res, mesh.bounds[1] + res
    axes = [np.arange(a + res / 2, b, res) for a, b in zip(lo, hi, strict=True)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1)
    inside = mesh.contains(pts.reshape(-1, 3)).reshape(pts.shape[:3])
    wall_distance = ndimage.distance_transform_edt(inside, sampling=res)
    centres, _ = ndimage.label(wall_distance >= clearance_m)
    seed = tuple(np.floor((start - lo) / res).astype(int))
    reached = centres == centres[seed]
    swept = ndimage.distance_transform_edt(~reached, sampling=res) <= clearance_m
    return float(np.count_nonzero(swept & inside)) * res**3


def test_a_slot_the_planner_never_enters_is_not_counted_but_its_mouth_is() -> None:
    from explorer.sim.ground_truth import flight_clearance_m

    mesh = room_with_slot(0.8)  # the sphere (0.6 m) fits, the planner (2 x 0.5 m) does not
    start = np.array([3.0, 2.0, 1.25])
    scene = scene_from_mesh("slot", mesh.vertices, mesh.faces, start)
    sphere = compute_ground_truth(scene, clearance_m=0.3, disk_cache=False)
    flown = compute_ground_truth(scene, disk_cache=False)
    assert flown.clearance_m == pytest.approx(flight_clearance_m(0.3, 0.2))
    assert sphere.feasible_free_volume_m3 == pytest.approx(6 * 4 * 2.5 + 3 * 0.8 * 2.5, rel=0.03)
    assert flown.feasible_free_volume_m3 < sphere.feasible_free_volume_m3 - 3.5
    assert not flown.is_feasible_at(np.array([[8.5, 2.0, 1.25]]))[0]  # deep in the slot
    independent = independent_feasible_m3(mesh, start, flown.clearance_m)
    assert flown.feasible_free_volume_m3 == pytest.approx(independent, rel=0.04)
