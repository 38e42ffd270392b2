"""Fuzzed scene files: whatever a scene.yaml holds, loading it gives a Scene or a SceneError naming the
file (never another exception, never a traceback), within the limits. Small limits keep each example
quick; the property is the same at any limits."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from explorer.errors import SceneError
from explorer.scene.limits import SceneLimits
from explorer.scene.loader import load_scene, scene_from_dict

TEMPLATE = {
    "name": "fuzz",
    "network": {"seed": 3, "nodes": {"a": [0, 0, 1.5], "b": [10, 0, 1.5], "c": [10, 6, 1.5]},
                "tunnels": [{"from": "a", "to": "b", "width": 2.5, "height": 2.5},
                            {"from": "b", "to": "c", "width": 2.0, "height": 2.0}],
                "chambers": [{"at": "c", "size": [4, 4, 3]}], "roughness": 0.1},
    "start": [2, 0, 1.5],
    "bounds": {"min": [-3, -3, 0], "max": [14, 10, 4]},
    "hazards": [{"name": "gas", "box": {"min": [8, 4, 0], "max": [12, 8, 3]}, "gas": "flammable"}],
    "robot": {"radius": 0.3, "max_speed_mps": 1.0, "endurance_s": 300},
    "sensor": {"range_m": 8, "h_res_deg": 2, "v_res_deg": 2},
    "missions": {"short": {"budget_s": 60}},
}
SMALL = SceneLimits(max_extent_m=60.0, max_triangles=40_000, max_truth_voxels=2_000_000, max_tunnel_length_m=200.0,
                    max_network_items=20, max_hazards=8, max_presets=8, max_rays_per_scan=20_000)

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(), st.integers(min_value=10**30, max_value=10**400),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e-38, -0.0, 5e-324, 1e308, 0.3, 2.5]),
    st.text(max_size=12), st.sampled_from(["a", "b", "c", "flammable", "dust", "../x", "", "é"]),
)
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.text(max_size=6), inner, max_size=4)),
                      max_leaves=10)


def _paths(node: object, prefix: tuple = ()) -> list[tuple]:
    """Every key path into the nested dicts and lists of `node`."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out += _paths(value, (*prefix, i))
    return out


PATHS = _paths(TEMPLATE)


@st.composite
def mutated_scenes(draw: st.DrawFn) -> dict:
    data = copy.deepcopy(TEMPLATE)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        node = data
        try:
            for key in path[:-1]:
                node = node[key]
            if draw(st.booleans()) and isinstance(node, dict):
                node.pop(path[-1], None)
            else:
                node[path[-1]] = draw(values)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation replaced a parent of this path
    return data


def _load(data: object) -> None:
    try:
        scene = scene_from_dict(data, file="fuzz.yaml", limits=SMALL, cache=False)
    except SceneError as exc:
        message = str(exc)
        assert message.startswith("fuzz.yaml") and "\n" not in message and len(message) < 400, message
        return
    assert math.isfinite(float(scene.bounds_max.sum())) and len(scene.faces) <= SMALL.max_triangles


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_scenes())
def test_a_mutated_scene_loads_or_names_its_field(data):
    _load(data)


@settings(max_examples=80, deadline=None)
@given(values)
def test_any_yaml_value_at_the_top_is_a_scene_error(data):
    _load(data)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.text(max_size=300))
def test_any_text_as_a_scene_file_is_a_scene_error_or_a_scene(tmp_path: Path, text: str):
    path = tmp_path / "scene.yaml"
    path.write_text(text, encoding="utf-8")
    try:
        load_scene(path, limits=SMALL, cache=False)
    except SceneError as exc:
        assert str(path) in str(exc)


@pytest.mark.parametrize("text", [
    "a: &x [*x]\n",                                                    # a recursive alias
    "- " * 500 + "x\n",                                                # deep nesting
    "name: x\nstart: !!python/object/apply:os.system ['true']\n",      # not a safe tag
    "\x00\x01",
    "name: " + "9" * 5000 + "\n",
])
def test_hostile_yaml_is_a_scene_error(tmp_path, text):
    path = tmp_path / "scene.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SceneError):
        load_scene(path, limits=SMALL, cache=False)


def test_the_template_itself_loads():
    scene = scene_from_dict(yaml.safe_load(yaml.safe_dump(TEMPLATE)), file="fuzz.yaml", limits=SMALL, cache=False)
    assert scene.name == "fuzz" and len(scene.hazards) == 1


@pytest.mark.parametrize("data", [{"name\nx": 1}, {"a" * 2000: 1}, {"name": "x", "start": "\n" * 50}])
def test_a_hostile_key_or_value_still_gives_a_one_line_error(data):
    _load(data)
