"""`explorer scene import`: units, up axes, the roomy start, leaks, limits and clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from explorer.cli import main
from explorer.errors import UserError
from explorer.scene import load_scene, mesh_import
from explorer.scene.importer import import_mesh
from explorer.scene.mesh_import import read_wall_mesh


def room(extents=(8.0, 5.0, 3.0), open_top: bool = False) -> trimesh.Trimesh:
    """A closed box room with its corner at the origin (or without its ceiling)."""
    mesh = trimesh.creation.box(extents=extents)
    mesh.apply_translation(np.asarray(extents) / 2)
    if open_top:
        keep = ~(mesh.triangles_center[:, 2] > extents[2] - 1e-6)
        mesh = trimesh.Trimesh(mesh.vertices, mesh.faces[keep], process=False)
    return mesh


def test_centimetres_are_scaled_and_y_up_is_turned_to_z(tmp_path: Path) -> None:
    mesh = room((800.0, 300.0, 500.0))  # centimetres, y up: 8 m long, 3 m high, 5 m deep
    path = tmp_path / "room.obj"
    mesh.export(path)
    wall = read_wall_mesh(path, up="y", units="cm")
    lo, hi = wall.bounds
    assert np.allclose(hi - lo, [8.0, 5.0, 3.0])
    assert wall.open_edges == 0 and not wall.warnings


def test_collada_says_its_own_unit(tmp_path: Path) -> None:
    path = tmp_path / "room.dae"
    room((800.0, 500.0, 300.0)).export(path)
    text = path.read_text()
    path.write_text(text.replace("<asset>", '<asset><unit meter="0.01" name="centimeter"/><up_axis>Z_UP</up_axis>', 1))
    lo, hi = read_wall_mesh(path).bounds
    assert np.allclose(hi - lo, [8.0, 5.0, 3.0], atol=1e-6)


def test_a_closed_room_gets_a_roomy_start_and_no_leak(tmp_path: Path) -> None:
    path = tmp_path / "room.ply"
    room().export(path)
    result = import_mesh(path, tmp_path / "scene")
    assert result.openings == [] and result.leak_message() is None
    assert np.allclose(result.start, [4.0, 2.5, 1.5], atol=0.3)
    assert result.start_clearance_m == pytest.approx(1.5, abs=0.3)
    scene = load_scene(tmp_path / "scene")
    assert scene.name == "room" and len(scene.faces) == 12


def test_an_open_ceiling_is_reported_as_a_leak_on_its_side(tmp_path: Path) -> None:
    path = tmp_path / "pit.ply"
    room(open_top=True).export(path)
    result = import_mesh(path, tmp_path / "scene", start=np.array([4.0, 2.5, 1.5]))
    assert result.openings and result.openings[0].side == "z max"
    assert result.openings[0].area_m2 == pytest.approx(8 * 5, rel=0.3)
    message = result.leak_message()
    assert message is not None and "z max" in message and "\n" not in message
    assert any("not closed" in w for w in result.warnings)


def test_too_many_triangles_is_refused_with_the_limit(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "room.stl"
    room().export(path)
    monkeypatch.setattr(mesh_import, "MAX_TRIANGLES", 10)
    with pytest.raises(UserError, match="more than the 10 a scene may hold"):
        read_wall_mesh(path)


def test_a_start_in_rock_writes_nothing(tmp_path: Path) -> None:
    path = tmp_path / "room.ply"
    room().export(path)
    with pytest.raises(UserError, match="start"):
        import_mesh(path, tmp_path / "scene", start=np.array([20.0, 2.5, 1.5]))
    assert not (tmp_path / "scene").exists()


@pytest.mark.parametrize(("args", "expected"), [
    (["nope.ply"], "no such mesh file"),
    (["room.txt"], "unsupported mesh format"),
    (["room.ply", "--start", "1,2"], "--start: expected X,Y,Z"),
    (["room.ply", "--units", "furlong"], "--units: expected one of"),
    (["room.ply", "--name", "bad name"], "--name: expected"),
])
def test_import_cli_errors_are_one_line(tmp_path: Path, capsys, monkeypatch, args, expected) -> None:
    monkeypatch.chdir(tmp_path)
    room().export(tmp_path / "room.ply")
    (tmp_path / "room.txt").write_text("not a mesh")
    assert main(["scene", "import", *args, "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and "\n" not in err and "Traceback" not in err


def test_import_cli_smoke(tmp_path: Path, capsys) -> None:
    room(open_top=True).export(tmp_path / "pit.glb")  # glTF is y-up: the open side ends up at y min
    assert main(["scene", "import", str(tmp_path / "pit.glb"), "--up", "z", "--start", "4,2.5,1.5",
                 "--name", "pit", "-o", str(tmp_path / "out")]) == 0
    captured = capsys.readouterr()
    assert "wrote" in captured.out and (tmp_path / "out" / "scene.yaml").is_file()
    assert "leaks" in captured.err and "z max" in captured.err
    assert load_scene(tmp_path / "out").name == "pit"


def test_the_start_is_never_inside_a_solid_rock(tmp_path: Path) -> None:
    hall = trimesh.creation.box(extents=(20.0, 6.0, 4.0))  # faces turned to the space inside, as scans are
    hall.apply_translation((10.0, 3.0, 2.0))
    hall.invert()
    rock = trimesh.creation.box(extents=(5.0, 5.0, 3.8))  # a closed rock pile: 2.5 m of "room" inside it
    rock.apply_translation((16.5, 3.0, 2.0))
    path = tmp_path / "hall.ply"
    trimesh.util.concatenate([hall, rock]).export(path)
    result = import_mesh(path, tmp_path / "scene")
    assert result.start[0] < 13.9  # in the hall (2 m of room), not inside the rock
    assert result.start_clearance_m == pytest.approx(2.0, abs=0.3)
