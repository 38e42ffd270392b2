"""Every scene CLI command, run in-process through the dispatcher."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import trimesh

from explorer.cli import main


def test_scenes_lists_the_bundled_ones(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    for name in ("mine", "mine-loops", "tjunction", "corridor"):
        assert name in out
    assert "Figure-1" in out


def test_scene_info_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scene", "info", "tjunction", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    for key in ("name", "bounds_min", "bounds_max", "start", "hazards", "reachable_free_volume_m3",
                "feasible_free_volume_m3", "mesh_triangles", "presets"):
        assert key in info
    assert info["name"] == "tjunction" and info["mesh_triangles"] > 0
    assert info["reachable_free_volume_m3"] == pytest.approx(18.5 * 6.25 + 8 * 6.25, rel=0.03)


def test_scene_info_text(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scene", "info", "corridor"]) == 0
    out = capsys.readouterr().out
    assert "reachable" in out and "corridor" in out
    assert "oracle      tour" in out and "m/s" in out


def test_scene_info_gives_the_oracles_tour(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scene", "info", "corridor", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert 8.0 < info["oracle_tour_m"] < 10.0  # into the dead end until its end wall is in range, and back
    assert info["oracle_time_s"] == pytest.approx(info["oracle_tour_m"] / info["robot"]["max_speed_mps"], abs=0.02)
    assert info["oracle_viewpoints"] >= 1 and info["oracle_coverage"] >= info["oracle_coverage_goal"] == 0.99
    assert main(["scene", "info", "corridor", "--json", "--no-oracle"]) == 0
    skipped = json.loads(capsys.readouterr().out)
    assert skipped["oracle_tour_m"] is None and skipped["feasible_free_volume_m3"] == info["feasible_free_volume_m3"]


def test_scene_preview_writes_a_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "mine.png"
    assert main(["scene", "preview", "mine", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


def test_scene_mesh_writes_the_built_mesh(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "walls.ply"
    assert main(["scene", "mesh", "corridor", "-o", str(out)]) == 0
    mesh = trimesh.load(str(out), force="mesh")
    assert len(mesh.faces) > 100
    assert main(["scene", "mesh", "corridor", "-o", str(tmp_path / "walls.xyz")]) == 2
    assert "unsupported mesh format" in capsys.readouterr().err


def test_scene_generate_then_load(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "gen"
    assert main(["scene", "generate", "--seed", "3", "--size", "small", "-o", str(folder)]) == 0
    assert (folder / "scene.yaml").is_file()
    assert main(["scene", "info", str(folder), "--json", "--no-oracle"]) == 0
    assert "wrote" in capsys.readouterr().out


def test_user_errors_are_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scene", "info", "no-such-scene"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("explorer: error: unknown scene") and err.count("\n") == 1
    bad = tmp_path / "scene.yaml"
    bad.write_text("name: x\nstart: [0, 0]\nmesh: a.ply\n")
    assert main(["scene", "info", str(bad)]) == 2
    assert "start" in capsys.readouterr().err
