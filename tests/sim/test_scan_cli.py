"""`explorer scan`: summary, JSON, PLY output, and user errors that name --at, run in-process."""

from __future__ import annotations

import json

import numpy as np
import open3d as o3d
import pytest
import trimesh

from explorer.cli import main


@pytest.fixture
def room(tmp_path):
    """A scene folder: a closed 10 x 6 x 3 m room from a PLY mesh, a fog box near one end."""
    mesh = trimesh.creation.box(extents=[10.0, 6.0, 3.0])
    mesh.apply_translation([5.0, 0.0, 1.5])
    mesh.export(tmp_path / "room.ply")
    (tmp_path / "scene.yaml").write_text(
        "name: room\n"
        "description: a closed room for the scan CLI test\n"
        "mesh: room.ply\n"
        "start: [2, 0, 1.5]\n"
        "hazards:\n"
        "  - {name: mist, box: {min: [7, -3, 0], max: [10, 3, 3]}, vision: fog}\n"
    )
    return tmp_path


def test_scan_json(room, capsys):
    assert main(["scan", str(room), "--at", "2,0,1.5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    keys = {"points", "min_range_m", "max_range_m", "vision", "gas", "observations", "scan_time_ms"}
    assert keys <= set(out)
    assert out["points"] > 30000
    # the nearest wall is the end wall x=0, 2 m away (floor and ceiling are outside the +-45 deg view)
    assert out["min_range_m"] == pytest.approx(2.0, abs=0.06)
    assert out["max_range_m"] <= 10.0 + 1e-3
    assert out["vision"] == "fog" and out["gas"] == "notFlammable"
    assert out["observations"][0]["kind"] == "vision" and out["observations"][0]["value"] == "fog"
    assert out["observations"][0]["position"][0] == pytest.approx(7.0, abs=1e-2)


def test_scan_summary_and_cloud(room, tmp_path, capsys):
    cloud = tmp_path / "cloud.ply"
    assert main(["scan", str(room / "scene.yaml"), "--at", "2, 0, 1.5", "-o", str(cloud)]) == 0
    text = capsys.readouterr().out
    assert "returns of" in text and "vision fog" in text and str(cloud) in text
    points = np.asarray(o3d.io.read_point_cloud(str(cloud)).points)
    assert len(points) > 30000
    assert points.min(axis=0) == pytest.approx([0.0, -3.0, 0.0], abs=0.05)


def test_scan_clear_room_returns_every_ray(room, tmp_path, capsys):
    clear = tmp_path / "clear"
    clear.mkdir()
    (clear / "scene.yaml").write_text(
        "name: clear-room\ndescription: no hazards\nmesh: ../room.ply\nstart: [2, 0, 1.5]\n"
    )
    assert main(["scan", str(clear), "--at", "5,0,1.5", "--json", "--seed", "3"]) == 0
    out = json.loads(capsys.readouterr().out)
    # a closed room no more than 10 m across: every ray comes back, nothing is degraded
    assert out["rays"] == out["points"] == 360 * 91 and out["no_return"] == 0
    assert out["vision"] == "clear" and out["observations"] == []
    assert out["max_range_m"] == pytest.approx(np.hypot(5.0, np.hypot(3.0, 1.5)), abs=0.05)


@pytest.mark.parametrize("at", ["1,2", "a,b,c", "1,2,3,4", "50,0,1.5", "nan,0,1"])
def test_bad_point_names_at(room, capsys, at):
    assert main(["scan", str(room), "--at", at]) == 2
    err = capsys.readouterr().err
    assert "--at" in err and "Traceback" not in err


def test_bad_output_names_o(room, tmp_path, capsys):
    assert main(["scan", str(room), "--at", "2,0,1.5", "-o", str(tmp_path / "nope" / "c.ply")]) == 2
    assert "-o" in capsys.readouterr().err


def test_bundled_corridor(capsys):
    from explorer.scene import load_scene

    scene = load_scene("corridor")
    at = ",".join(str(v) for v in scene.start)
    assert main(["scan", "corridor", "--at", at, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["points"] > 0 and out["vision"] in ("clear", "fog", "dust", "smoke", "dirt")
