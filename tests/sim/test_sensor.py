"""The ToF sensor against analytic answers: ranges in a closed box, max range, hazard degradation, gas
readings, occlusion of hazards by walls, determinism per seed."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from explorer.common.scan import Scan
from explorer.scene.model import Box, Hazard, Scene, SensorSpec
from explorer.sim import MEDIA, Medium, ToFSensor, ray_directions
from explorer.sim.hazards import slab_intersect

NOISE = 0.01


def box_scene(extents, centre, hazards=(), extra: trimesh.Trimesh | None = None) -> Scene:
    """A closed box room (walls facing inwards do not matter to ray casting) plus optional extra walls."""
    mesh = trimesh.creation.box(extents=extents)
    mesh.apply_translation(centre)
    if extra is not None:
        mesh = trimesh.util.concatenate([mesh, extra])
    lo = np.asarray(centre, float) - np.asarray(extents, float) / 2
    hi = np.asarray(centre, float) + np.asarray(extents, float) / 2
    return Scene(
        name="box", description="", vertices=np.asarray(mesh.vertices, float), faces=np.asarray(mesh.faces),
        start=np.asarray(centre, float), bounds_min=lo, bounds_max=hi, hazards=tuple(hazards),
    )


def analytic_box_distance(origin, dirs, lo, hi) -> np.ndarray:
    """Distance from an inside point along each unit ray to the walls of the box [lo, hi]."""
    d = dirs.astype(np.float64)
    with np.errstate(divide="ignore"):
        t = np.where(d > 0, (hi - origin) / d, np.where(d < 0, (lo - origin) / d, np.inf))
    return t.min(axis=1)


def tunnel(hazards=(), extra=None) -> Scene:
    """A 40 m x 4 m x 3 m tunnel along x, from x=-20 to 20."""
    return box_scene([40.0, 4.0, 3.0], [0.0, 0.0, 1.5], hazards, extra)


def fog_box(x0=3.0, x1=12.0, value="fog") -> Hazard:
    return Hazard(value, Box(np.array([x0, -2.0, 0.0]), np.array([x1, 2.0, 3.0])), vision=value)


def test_default_direction_table():
    dirs = ray_directions(SensorSpec())
    assert dirs.shape == (360 * 91, 3) and dirs.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=1), 1.0, atol=1e-6)
    elevation = np.degrees(np.arcsin(dirs[:, 2]))
    assert elevation.min() == pytest.approx(-45.0, abs=1e-3)
    assert elevation.max() == pytest.approx(45.0, abs=1e-3)
    assert np.any(np.all(np.isclose(dirs, [1.0, 0.0, 0.0], atol=1e-6), axis=1))  # the horizontal ray


def test_ranges_match_analytic_distances_in_a_box():
    lo, hi = np.array([-4.0, -3.0, 0.0]), np.array([4.0, 3.0, 4.0])
    scene = box_scene([8.0, 6.0, 4.0], [0.0, 0.0, 2.0])
    spec = SensorSpec(v_fov_deg=180.0, noise_std_m=NOISE)
    origin = np.array([1.0, -0.5, 1.2])
    scan = ToFSensor(scene, spec, seed=3).scan(origin)
    assert scan.hit.all() and len(scan.hit) == len(ray_directions(spec))
    expected = analytic_box_distance(origin, ray_directions(spec), lo, hi)
    error = scan.ranges_m - expected
    assert np.abs(error).max() < 6 * NOISE
    assert abs(error.std() - NOISE) < 0.1 * NOISE  # the noise is the spec's
    up = scan.endpoints[np.argmax(ray_directions(spec)[:, 2])]
    assert up[2] == pytest.approx(4.0, abs=6 * NOISE)
    np.testing.assert_allclose(up[:2], origin[:2], atol=1e-4)
    assert scan.vision == "clear" and scan.gas == "notFlammable" and scan.observations == ()


def test_noiseless_ranges_are_exact():
    scene = box_scene([8.0, 6.0, 4.0], [0.0, 0.0, 2.0])
    spec = SensorSpec(noise_std_m=0.0, h_res_deg=2.0, v_res_deg=2.0)
    origin = np.array([-2.0, 1.0, 2.5])
    scan = ToFSensor(scene, spec).scan(origin)
    lo, hi = np.array([-4.0, -3.0, 0.0]), np.array([4.0, 3.0, 4.0])
    expected = analytic_box_distance(origin, ray_directions(spec), lo, hi)
    np.testing.assert_allclose(scan.ranges_m, expected, atol=1e-4)


def test_no_return_beyond_range():
    spec = SensorSpec(range_m=10.0)
    scan = ToFSensor(tunnel(), spec).scan(np.array([0.0, 0.0, 1.5]))
    ranges = scan.ranges_m
    assert (~scan.hit).sum() > 100  # along the tunnel nothing comes back within 10 m
    np.testing.assert_allclose(ranges[~scan.hit], 10.0, atol=1e-4)
    assert ranges[scan.hit].max() <= 10.0 + 1e-4
    along = np.abs(ray_directions(spec)[:, 0]) > 0.999
    assert not scan.hit[along].any()


def test_deterministic_per_seed():
    scene = tunnel()
    origin = np.array([1.0, 0.5, 1.0])
    a, b = ToFSensor(scene, seed=7), ToFSensor(scene, seed=7)
    first_a, first_b = a.scan(origin), b.scan(origin)
    np.testing.assert_array_equal(first_a.endpoints, first_b.endpoints)
    np.testing.assert_array_equal(a.scan(origin).endpoints, b.scan(origin).endpoints)
    assert not np.array_equal(first_a.endpoints, a.scan(origin).endpoints)  # fresh noise each scan
    other = ToFSensor(scene, seed=8).scan(origin)
    assert not np.array_equal(first_a.endpoints, other.endpoints)


def test_fog_shortens_range_drops_rays_and_is_reported():
    origin = np.array([0.0, 0.0, 1.5])
    spec = SensorSpec(noise_std_m=0.0)
    clear = ToFSensor(tunnel(), spec).scan(origin)
    sensor = ToFSensor(tunnel([fog_box()]), spec, seed=1)
    foggy = sensor.scan(origin)
    pen = MEDIA["fog"].penetration_m
    assert len(foggy.hit) < len(clear.hit)  # dropped rays are not in the arrays
    assert (foggy.ranges_m > 3.0 + pen + 1e-3).sum() < (clear.ranges_m > 3.0 + pen + 1e-3).sum()
    assert foggy.endpoints[:, 0].max() <= 3.0 + pen + 1e-3  # nothing gets further than the penetration
    assert foggy.vision == "fog"
    (obs,) = foggy.observations
    assert obs.kind == "vision" and obs.value == "fog" and obs.rays > 100
    assert obs.position[0] == pytest.approx(3.0, abs=1e-3)  # the mean entry point lies on the fog's face
    assert obs.points.shape[1] == 3 and 0 < len(obs.points) <= obs.rays
    # backscatter: returns inside the fog that are not on a wall
    pts = foggy.points
    inside = (pts[:, 0] > 3.01) & (np.abs(pts[:, 1]) < 1.95) & (pts[:, 2] > 0.05) & (pts[:, 2] < 2.95)
    assert inside.sum() > 0.02 * obs.rays
    # rays that never reach the fog are untouched
    behind = ray_directions(spec)[:, 0] < 0
    n_behind = behind.sum()
    np.testing.assert_allclose(np.sort(foggy.ranges_m[foggy.endpoints[:, 0] < 0]),
                               np.sort(clear.ranges_m[behind & (clear.endpoints[:, 0] < 0)]), atol=1e-4)
    assert n_behind > 0


@pytest.mark.parametrize("value", ["dust", "smoke", "dirt"])
def test_each_obscurant_is_reported_with_its_value(value):
    scan = ToFSensor(tunnel([fog_box(value=value)])).scan(np.array([0.0, 0.0, 1.5]))
    assert scan.vision == value and scan.observations[0].value == value


def test_inside_fog_everything_is_short():
    scene = tunnel([fog_box(-20.0, 20.0)])
    scan = ToFSensor(scene, SensorSpec(noise_std_m=0.0)).scan(np.array([0.0, 0.0, 1.5]))
    assert scan.vision == "fog"
    assert scan.ranges_m.max() <= MEDIA["fog"].penetration_m + 1e-4
    assert scan.observations[0].position == pytest.approx([0.0, 0.0, 1.5], abs=1e-6)


def test_a_wall_hides_a_hazard_behind_it():
    wall = trimesh.creation.box(extents=[0.1, 4.0, 3.0])
    wall.apply_translation([2.0, 0.0, 1.5])
    gas = Hazard("gas", Box(np.array([2.5, -2.0, 0.0]), np.array([4.0, 2.0, 3.0])), gas="flammable")
    scene = tunnel([fog_box(), gas], extra=wall)
    scan = ToFSensor(scene).scan(np.array([0.0, 0.0, 1.5]))
    assert scan.observations == () and scan.vision == "clear" and scan.gas == "notFlammable"
    assert len(scan.hit) == len(ray_directions(scene.sensor))  # nothing dropped either


def test_gas_is_read_only_within_gas_range():
    gas = Hazard("gas", Box(np.array([3.0, -2.0, 0.0]), np.array([6.0, 2.0, 3.0])), gas="flammable")
    sensor = ToFSensor(tunnel([gas]), gas_range_m=4.0)
    near = sensor.scan(np.array([0.0, 0.0, 1.5]))
    assert near.gas == "flammable" and near.vision == "clear"
    (obs,) = near.observations
    assert obs.kind == "gas" and obs.value == "flammable" and obs.position[0] == pytest.approx(3.0, abs=1e-3)
    # only the rays whose entry point is within 4 m read it
    assert np.linalg.norm(obs.points - np.float32([0.0, 0.0, 1.5]), axis=1).max() < 4.0
    far = sensor.scan(np.array([-1.5, 0.0, 1.5]))  # 4.5 m from the gas
    assert far.gas == "notFlammable" and far.observations == ()


def test_hazards_do_not_occlude_walls_for_clear_rays():
    gas = Hazard("gas", Box(np.array([3.0, -2.0, 0.0]), np.array([6.0, 2.0, 3.0])), gas="flammable")
    clear_box = Hazard("air", Box(np.array([-6.0, -2.0, 0.0]), np.array([-3.0, 2.0, 3.0])), vision="clear")
    spec = SensorSpec(noise_std_m=0.0)
    origin = np.array([0.0, 0.0, 1.5])
    with_hazards = ToFSensor(tunnel([gas, clear_box]), spec).scan(origin)
    plain = ToFSensor(tunnel(), spec).scan(origin)
    np.testing.assert_array_equal(with_hazards.endpoints, plain.endpoints)
    np.testing.assert_array_equal(with_hazards.hit, plain.hit)
    assert all(o.kind == "gas" for o in with_hazards.observations)


def test_custom_spec_and_bad_spec():
    spec = SensorSpec(h_fov_deg=90.0, v_fov_deg=0.0, h_res_deg=1.0)
    dirs = ray_directions(spec)
    assert dirs.shape == (91, 3) and np.allclose(dirs[:, 2], 0.0)
    with pytest.raises(ValueError):
        ray_directions(dataclasses.replace(spec, h_res_deg=0.0))
    with pytest.raises(ValueError):
        ToFSensor(tunnel(), SensorSpec(range_m=0.0))


@pytest.fixture
def no_scatter(monkeypatch):
    """Obscurants that only shorten the range (no backscatter, no drops): deterministic geometry."""
    for value, medium in list(MEDIA.items()):
        monkeypatch.setitem(MEDIA, value, Medium(medium.penetration_m, 0.0, 0.0))


def along_x(scan: Scan, spec: SensorSpec) -> np.ndarray:
    """The endpoint of the horizontal ray towards +x."""
    return scan.endpoints[np.argmax(ray_directions(spec)[:, 0])]


def test_range_budget_in_a_deep_fog_bank(no_scatter):
    spec = SensorSpec(noise_std_m=0.0)
    scan = ToFSensor(tunnel([fog_box(3.0, 20.0)]), spec).scan(np.array([0.0, 0.0, 1.5]))
    assert len(scan.hit) == len(ray_directions(spec))
    dirs = ray_directions(spec)
    # entry distance into the fog (its face x=3) for rays heading +x, and where the budget runs out
    fwd = dirs[:, 0] > 0.05
    entry = 3.0 / dirs[fwd, 0]
    limit = entry + (10.0 - entry) * MEDIA["fog"].penetration_m / 10.0
    ranges, hit = scan.ranges_m[fwd], scan.hit[fwd]
    reached = entry < 10.0
    assert np.all(ranges <= np.where(reached, limit, 10.0) + 1e-3)
    np.testing.assert_allclose(ranges[~hit & reached], limit[~hit & reached], atol=1e-3)
    assert along_x(scan, spec)[0] == pytest.approx(3.0 + 7.0 * 0.3, abs=1e-3)


def test_thin_fog_hides_less_than_thick_fog(no_scatter):
    spec = SensorSpec(noise_std_m=0.0)
    wall = trimesh.creation.box(extents=[0.1, 4.0, 3.0])
    wall.apply_translation([6.05, 0.0, 1.5])  # its face at x=6
    origin = np.array([0.0, 0.0, 1.5])
    thin = ToFSensor(tunnel([fog_box(3.0, 4.0)], extra=wall), spec).scan(origin)
    end = along_x(thin, spec)  # budget at the wall: 6 + 1 m of fog x (10/3 - 1) = 8.33 < 10
    assert end[0] == pytest.approx(6.0, abs=1e-3) and thin.hit[np.argmax(ray_directions(spec)[:, 0])]
    thick = ToFSensor(tunnel([fog_box(3.0, 6.0)], extra=wall), spec).scan(origin)
    end = along_x(thick, spec)  # 3 m of fog: the budget ends at 3 + 7 x 0.3 = 5.1, before the wall
    assert end[0] == pytest.approx(5.1, abs=1e-3) and not thick.hit[np.argmax(ray_directions(spec)[:, 0])]


def test_media_on_one_ray_add_up(no_scatter):
    spec = SensorSpec(noise_std_m=0.0)
    scene = tunnel([fog_box(3.0, 4.0), fog_box(5.0, 6.0, value="dust")])
    scan = ToFSensor(scene, spec).scan(np.array([0.0, 0.0, 1.5]))
    # spent: 4 + 7/3 at x=4, +1 at x=5, then 4 per metre of dust: 10 is reached at x = 5 + (10 - 22/3) / 4
    assert along_x(scan, spec)[0] == pytest.approx(5.0 + (10.0 - 22.0 / 3.0) / 4.0, abs=1e-3)
    assert {o.value for o in scan.observations} == {"fog", "dust"}


@settings(max_examples=30, deadline=None)
@given(
    origin=arrays(np.float64, 3, elements=st.floats(-5, 5)),
    corner=arrays(np.float64, 3, elements=st.floats(-4, 4)),
    size=arrays(np.float64, 3, elements=st.floats(0.2, 4)),
)
def test_slab_intersection_matches_sampling(origin, corner, size):
    dirs = ray_directions(SensorSpec(h_res_deg=15.0, v_res_deg=15.0, v_fov_deg=180.0))
    safe = np.where(np.abs(dirs) < 1e-12, 1e-12, dirs)
    t_enter, t_exit = slab_intersect(origin, np.ascontiguousarray((1.0 / safe).T, np.float32), corner, corner + size)
    samples = np.linspace(0.0, 20.0, 401)  # every 5 cm
    pts = origin + samples[None, :, None] * dirs.astype(np.float64)[:, None, :]  # (rays, samples, 3)
    lo, hi = corner, corner + size
    inside = np.all((pts >= lo - 1e-4) & (pts <= hi + 1e-4), axis=2)
    deep = np.all((pts > lo + 0.02) & (pts < hi - 0.02), axis=2)
    meets = (t_enter < t_exit)[:, None]
    within = (samples[None, :] >= t_enter[:, None] + 0.02) & (samples[None, :] <= t_exit[:, None] - 0.02)
    outside = (samples[None, :] < t_enter[:, None] - 0.02) | (samples[None, :] > t_exit[:, None] + 0.02)
    assert inside[meets & within].all()
    assert not deep[meets & outside].any()  # (grazing a face counts as either)
    assert not deep[~meets[:, 0]].any()


def test_bundled_tjunction_scan_stays_inside_the_walls():
    from explorer.scene import load_scene

    scene = load_scene("tjunction")
    scan = ToFSensor(scene).scan(scene.start)
    assert scan.hit.all()  # a closed junction within 10 m: every ray returns
    e = scan.endpoints
    assert np.all((e >= scene.bounds_min - 0.05) & (e <= scene.bounds_max + 0.05))
    assert scan.ranges_m.min() > scene.robot.radius_m  # the start is clear of the walls
