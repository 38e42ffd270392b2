"""Scene limits: what a scene would cost is refused, with the limit and the field named, before anything
is meshed or allocated; every bundled and generated scene stays within them."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from explorer.errors import SceneError, UserError
from explorer.scene import load_scene
from explorer.scene.format import Checker, check_box_cost, check_network_cost, parse_network
from explorer.scene.generator import generate_scene
from explorer.scene.limits import DEFAULT_LIMITS, SceneLimits, estimated_triangles, rays_per_scan
from explorer.scene.model import SensorSpec
from explorer.sim.sensor import direction_grid_shape

# One tunnel 2 km long, 20 m wide and high: under 150 bytes, once 1.7 M triangles and 100 M voxels.
LONG_TUNNEL = """name: long
network:
  nodes: {a: [0, 0, 10], b: [2000, 0, 10]}
  tunnels: [{from: a, to: b, width: 20, height: 20}]
start: [5, 0, 10]
"""
SMALL = {"name": "small", "network": {"nodes": {"a": [0, 0, 1.5], "b": [12, 0, 1.5]},
                                      "tunnels": [{"from": "a", "to": "b", "width": 2.5, "height": 2.5}]},
         "start": [2, 0, 1.5]}


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    return path


def _refused(tmp_path: Path, data: dict | str) -> str:
    text = data if isinstance(data, str) else yaml.safe_dump(data)
    with pytest.raises(SceneError) as err:
        load_scene(_write(tmp_path, text))
    return str(err.value)


def _small(**changes: object) -> dict:
    data = yaml.safe_load(yaml.safe_dump(SMALL))
    data.update(changes)
    return data


def test_a_2km_tunnel_is_refused_before_meshing_naming_the_limit(tmp_path):
    assert len(LONG_TUNNEL.encode()) < 150
    t0 = time.monotonic()
    message = _refused(tmp_path, LONG_TUNNEL)
    assert time.monotonic() - t0 < 2.0  # no meshing: the 1.7 M triangles took 11 s
    assert "network: " in message and "max_extent_m" in message and "500 m" in message and "2020 m" in message


def test_a_sensor_of_millions_of_rays_is_refused(tmp_path):
    message = _refused(tmp_path, _small(sensor={"h_res_deg": 0.01, "v_res_deg": 0.01}))
    assert "sensor.h_res_deg" in message and "max_rays_per_scan" in message and "200000" in message


@pytest.mark.parametrize("spec", [
    SensorSpec(), SensorSpec(h_res_deg=0.5, v_res_deg=0.5), SensorSpec(h_fov_deg=90, h_res_deg=0.7),
    SensorSpec(v_fov_deg=180, v_res_deg=3), SensorSpec(h_fov_deg=359.9, h_res_deg=2.5, v_fov_deg=0.1),
    SensorSpec(h_fov_deg=45, h_res_deg=45, v_fov_deg=10, v_res_deg=45),
])
def test_rays_per_scan_counts_what_the_sensor_casts(spec):
    rows, cols = direction_grid_shape(spec)
    assert rays_per_scan(spec) == rows * cols


def test_rays_per_scan_of_an_absurd_resolution_is_infinite_not_an_error():
    assert rays_per_scan(SensorSpec(h_res_deg=1e-320)) == float("inf")


def test_an_integer_of_400_digits_names_its_field(tmp_path):
    message = _refused(tmp_path, _small(start=[int("9" * 400), 0, 1.5]))
    assert "start[0]" in message and "400 digits" in message
    assert len(message) < 200


def test_an_integer_yaml_cannot_parse_is_a_scene_error(tmp_path):
    text = LONG_TUNNEL.replace("start: [5,", "start: [" + "9" * 5000 + ",")
    assert "9" * 5000 in text
    message = _refused(tmp_path, text)
    assert "not valid YAML" in message


def test_yaml_nested_too_deep_is_a_scene_error(tmp_path):
    message = _refused(tmp_path, "name: deep\nstart: " + "[" * 20000 + "]" * 20000 + "\n")
    assert "YAML" in message or "start" in message


def test_a_huge_yaml_file_is_refused_unread(tmp_path):
    text = yaml.safe_dump(SMALL) + "description: " + "x" * (DEFAULT_LIMITS.max_yaml_bytes + 1) + "\n"
    assert "max_yaml_bytes" in _refused(tmp_path, text)


@pytest.mark.parametrize(("field", "value", "named"), [
    ("robot", {"max_speed_mps": 1.175494351e-38}, "robot.max_speed_mps"),
    ("robot", {"endurance_s": 1e12}, "robot.endurance_s"),
    ("robot", {"radius": 1e-30}, "robot.radius"),
    ("sensor", {"rate_hz": 1e9}, "sensor.rate_hz"),
    ("sensor", {"range_m": 1e6}, "sensor.range_m"),
    ("sensor", {"noise_std_m": 50}, "sensor.noise_std_m"),
    ("start", [1e300, 0, 1.5], "start[0]"),
    ("missions", {"p": {"budget_s": 1e-300}}, "missions.p.budget_s"),
])
def test_every_float_has_sane_bounds(tmp_path, field, value, named):
    assert named in _refused(tmp_path, _small(**{field: value}))


def test_tunnel_sizes_and_seed_are_bounded(tmp_path):
    data = _small()
    data["network"]["tunnels"][0]["width"] = 1e-9
    assert "network.tunnels[0].width" in _refused(tmp_path, data)
    data = _small()
    data["network"]["seed"] = -1
    assert "network.seed" in _refused(tmp_path, data)


def test_a_huge_box_is_refused_for_its_voxels(tmp_path):
    message = _refused(tmp_path, _small(bounds={"min": [-200, -200, -50], "max": [200, 200, 50]}))
    assert "bounds: " in message and "max_truth_voxels" in message


def test_long_tunnels_in_all_are_refused(tmp_path):
    nodes = {f"n{i}": [float((i % 2) * 400), float(i * 2), 1.5] for i in range(12)}
    tunnels = [{"from": f"n{i}", "to": f"n{i + 1}", "width": 2, "height": 2} for i in range(11)]
    data = _small(network={"nodes": nodes, "tunnels": tunnels}, start=[1, 0, 1.5])
    assert "max_tunnel_length_m" in _refused(tmp_path, data)


def test_too_many_nodes_are_refused(tmp_path):
    limits = SceneLimits(max_network_items=10)
    nodes = {f"n{i}": [float(i), 0.0, 1.5] for i in range(11)}
    with pytest.raises(SceneError, match=r"network\.nodes: 11 entries.*max_network_items"):
        parse_network(Checker("x.yaml", limits), {"nodes": nodes, "tunnels": []})


def test_an_estimated_triangle_count_over_the_limit_is_refused(tmp_path):
    data = _small()
    with pytest.raises(SceneError, match="max_triangles") as err:
        load_scene(_write(tmp_path, yaml.safe_dump(data)), limits=SceneLimits(max_triangles=500))
    assert "network: " in str(err.value)


@pytest.mark.parametrize("name", ["corridor", "tjunction", "mine-loops", "mine"])
def test_the_triangle_estimate_is_close_for_the_bundled_scenes(name):
    scene = load_scene(name)
    estimate = estimated_triangles(scene.network)
    assert 0.6 < estimate / len(scene.faces) < 1.4, (estimate, len(scene.faces))


def test_large_generated_scenes_are_within_the_limits():
    c = Checker("generated")
    for seed in range(20):
        data = generate_scene(seed, "large")
        spec = parse_network(c, data["network"])
        lo, hi = np.array(data["bounds"]["min"], float), np.array(data["bounds"]["max"], float)
        check_box_cost(c, lo, hi, "bounds")
        check_network_cost(c, spec, (lo, hi))


def test_ground_truth_refuses_a_resolution_too_fine_for_the_scene():
    from explorer.sim.ground_truth import compute_ground_truth

    with pytest.raises(UserError, match="resolution_m.*max_truth_voxels"):
        compute_ground_truth(load_scene("mine"), resolution_m=0.005)
