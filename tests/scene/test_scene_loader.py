"""The scene.yaml loader: bundled scenes load, and every kind of bad file names its field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from explorer.errors import SceneError, UnknownNameError
from explorer.scene import list_scenes, load_scene, scene_from_mesh

GOOD = {
    "name": "tiny",
    "description": "two tunnels",
    "network": {
        "seed": 7,
        "nodes": {"a": [0, 0, 1.5], "b": [25, 0, 1.5], "c": [25, 18, 1.5]},
        "tunnels": [{"from": "a", "to": "b", "width": 3.0, "height": 2.6},
                    {"from": "b", "to": "c", "width": 0.5, "height": 0.5}],
        "chambers": [{"at": "c", "size": [12, 10, 5]}],
        "roughness": 0.15,
    },
    "start": [2, 0, 1.5],
    "bounds": {"min": [-5, -5, 0], "max": [60, 40, 8]},
    "hazards": [{"name": "gas-pocket", "box": {"min": [30, -2, 0], "max": [40, 2, 4]}, "gas": "flammable"},
                {"name": "dusty", "box": {"min": [24, 8, 0], "max": [27, 12, 4]}, "vision": "dust"}],
    "robot": {"radius": 0.3, "max_speed_mps": 1.0, "endurance_s": 900},
    "sensor": {"range_m": 10.0, "h_fov_deg": 360, "v_fov_deg": 90, "h_res_deg": 1.0, "v_res_deg": 1.0,
               "rate_hz": 5, "noise_std_m": 0.01},
    "missions": {"unlimited": {"budget_s": None}, "budget-470": {"budget_s": 470}},
}


def write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def edited(path: str, value) -> dict:
    """A deep copy of GOOD with the dotted `path` (list indices as numbers) set to `value`
    (`value` is `...`: the key is deleted)."""
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    keys = [int(k) if k.isdigit() else k for k in path.split(".")]
    node = data
    for k in keys[:-1]:
        node = node[k]
    if value is ...:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return data


def test_bundled_scenes_load_with_their_presets() -> None:
    assert {"mine", "mine-loops", "tjunction", "corridor"} <= set(list_scenes())
    mine = load_scene("mine")
    assert set(mine.missions) == {"problem-1", "problem-2", "problem-3", "problem-4"}
    assert mine.missions["problem-2"].budget_s == 165 and mine.missions["problem-1"].budget_s is None
    assert load_scene("mine-loops").missions["problem-5"].budget_s is None
    assert {h.gas for h in mine.hazards} >= {"flammable"} and {h.vision for h in mine.hazards} >= {"fog", "dust"}
    assert mine.faces.dtype == np.int64 and mine.vertices.shape[1] == 3


def test_good_file_loads_every_field(tmp_path: Path) -> None:
    scene = load_scene(write(tmp_path, GOOD))
    assert scene.name == "tiny" and scene.source == tmp_path / "scene.yaml"
    np.testing.assert_allclose(scene.bounds_min, [-5, -5, 0])
    assert scene.network is not None and scene.network.tunnels[1].width_m == 0.5
    assert scene.network.chambers[0].size_m == (12.0, 10.0, 5.0)
    assert scene.hazards[1].vision == "dust" and scene.hazards[0].gas == "flammable"
    assert scene.robot.radius_m == 0.3 and scene.sensor.rate_hz == 5
    assert scene.missions["budget-470"].budget_s == 470
    # a folder works as well as the file
    assert load_scene(tmp_path).name == "tiny"


def test_defaults_missions_and_mesh_bounds(tmp_path: Path) -> None:
    data = edited("missions", ...)
    del data["bounds"]
    scene = load_scene(write(tmp_path, data))
    assert list(scene.missions) == ["unlimited"] and scene.missions["unlimited"].budget_s is None
    np.testing.assert_allclose(scene.bounds_min, scene.vertices.min(axis=0))
    np.testing.assert_allclose(scene.bounds_max, scene.vertices.max(axis=0))


def test_mesh_file_scene(tmp_path: Path) -> None:
    box = trimesh.creation.box(extents=[10, 6, 3])
    box.export(str(tmp_path / "box.ply"))
    data = {"name": "box", "mesh": "box.ply", "start": [0, 0, 0]}
    scene = load_scene(write(tmp_path, data))
    assert len(scene.faces) == 12 and scene.network is None
    with pytest.raises(SceneError, match=r"start: .*outside the closed wall mesh"):
        load_scene(write(tmp_path, {"name": "box", "mesh": "box.ply", "start": [0, 0, 0],
                                    "bounds": {"min": [-9, -9, -9], "max": [9, 9, 9]}} | {"start": [7, 0, 0]}))


@pytest.mark.parametrize(
    ("path", "value", "field", "expected"),
    [
        ("colour", "red", "colour", "unknown key"),
        ("name", ..., "name", "missing required key"),
        ("start", ..., "start", "missing required key"),
        ("name", "bad name!", "name", "letters, digits"),
        ("start", [1, 2], "start", "list of 3 numbers"),
        ("start", [1, "x", 2], "start[1]", "expected a number"),
        ("start", [-20, 0, 1.5], "start", "outside the bounds"),
        ("start", [10, 10, 1.5], "start", "in rock"),
        ("start", [5, 1.45, 1.5], "start", "from a wall"),
        ("hazards.1.box.min", [30, 8, 0], "hazards[1].box.min", "min < max"),
        ("hazards.1.vision", "haze", "hazards[1].vision", "fog | dust | smoke | dirt"),
        ("hazards.0.gas", "explosive", "hazards[0].gas", "flammable | notFlammable"),
        ("hazards.0.smell", "bad", "hazards[0].smell", "unknown key"),
        ("hazards.1.name", "gas-pocket", "hazards[1].name", "duplicate"),
        ("network.tunnels.0.width", 0, "network.tunnels[0].width", "> 0"),
        ("network.tunnels.0.width", True, "network.tunnels[0].width", "expected a number"),
        ("network.tunnels.1.to", "zz", "network.tunnels[1].to", "unknown node"),
        ("network.tunnels.0.height", ..., "network.tunnels[0].height", "missing required key"),
        ("network.chambers.0.size", [12, -1, 5], "network.chambers[0].size[1]", "> 0"),
        ("network.seed", 1.5, "network.seed", "integer"),
        ("robot.radius", -0.3, "robot.radius", "> 0"),
        ("sensor.h_fov_deg", 400, "sensor.h_fov_deg", "<= 360"),
        ("missions.budget-470.budget_s", "soon", "missions.budget-470.budget_s", "expected a number"),
        ("bounds.max", [60, 40], "bounds.max", "list of 3"),
    ],
)
def test_bad_files_name_the_field(tmp_path: Path, path: str, value, field: str, expected: str) -> None:
    file = write(tmp_path, edited(path, value))
    with pytest.raises(SceneError) as err:
        load_scene(file)
    assert err.value.field == field, str(err.value)
    assert expected in str(err.value)
    assert str(file) in str(err.value)


def test_mesh_and_network_are_exclusive_and_one_is_needed(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match="exactly one of"):
        load_scene(write(tmp_path, edited("mesh", "walls.ply")))
    with pytest.raises(SceneError, match="exactly one of"):
        load_scene(write(tmp_path, edited("network", ...)))


def test_mesh_that_does_not_load(tmp_path: Path) -> None:
    (tmp_path / "broken.ply").write_text("ply\nthis is not a mesh\n")
    data = {"name": "broken", "mesh": "broken.ply", "start": [0, 0, 0]}
    with pytest.raises(SceneError) as err:
        load_scene(write(tmp_path, data))
    assert err.value.field == "mesh"
    with pytest.raises(SceneError, match="not found"):
        load_scene(write(tmp_path, data | {"mesh": "missing.obj"}))


def test_not_yaml_and_unknown_names(tmp_path: Path) -> None:
    (tmp_path / "scene.yaml").write_text("name: [unclosed\n")
    with pytest.raises(SceneError, match="not valid YAML"):
        load_scene(tmp_path / "scene.yaml")
    with pytest.raises(UnknownNameError):
        load_scene("no-such-scene")
    with pytest.raises(SceneError, match="no such file"):
        load_scene(str(tmp_path / "nothing" / "scene.yaml"))


def test_extra_scene_dirs_from_the_environment(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    folder = tmp_path / "extra" / "tiny"
    folder.mkdir(parents=True)
    write(folder, GOOD)
    monkeypatch.setenv("EXPLORER_SCENES_DIR", str(tmp_path / "extra"))
    assert "tiny" in list_scenes()
    assert load_scene("tiny").source == folder / "scene.yaml"


def test_scene_from_mesh_defaults() -> None:
    box = trimesh.creation.box(extents=[4, 4, 2])
    scene = scene_from_mesh("box", box.vertices, box.faces, [0, 0, 0])
    np.testing.assert_allclose(scene.bounds_max, [2, 2, 1])
    assert scene.missions["unlimited"].budget_s is None
