"""SDF worlds assembled from their tiles, and corpus scenes built from a repository's files."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from explorer.errors import UserError
from explorer.scene import load_scene
from explorer.scene.corpus_build import build_corpus
from explorer.scene.sdf_world import assemble, in_section, model_collisions, pose_matrix, world_placements

TILE_SDF = """<?xml version="1.0" ?>
<sdf version="1.6"><model name="tile"><static>true</static>
  <link name="link"><pose>0 0 0 0 0 0</pose>
    <collision name="walls"><geometry><mesh><uri>model://tile/meshes/tile.obj</uri><scale>2 1 1</scale></mesh>
    </geometry></collision>
    <collision name="floor"><pose>0 0 -1 0 0 0</pose><geometry><box><size>4 4 0.001</size></box></geometry></collision>
    <visual name="visual"><geometry><mesh><uri>model://tile/meshes/tile.obj</uri></mesh></geometry></visual>
  </link></model></sdf>
"""
WORLD = """
<?xml version="1.0" ?>
<sdf version="1.6"><world name="w">
  <include><uri>model://tile</uri><name>a</name><pose>10 0 0 0 0 0</pose></include>
  <include><uri>model://tile</uri><name>b</name><pose>30 0 -5 0 0 1.5708</pose></include>
  <include><uri>model://artifact</uri><name>c</name><pose>12 0 0 0 0 0</pose></include>
</world></sdf>
"""


def test_pose_is_yaw_pitch_roll_then_translation() -> None:
    m = pose_matrix("1 2 3 0 0 1.5707963")
    assert np.allclose(m[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-6) and np.allclose(m[:3, 3], [1, 2, 3])
    roll = pose_matrix("0 0 0 1.5707963 0 0")
    assert np.allclose(roll[:3, :3] @ [0, 1, 0], [0, 0, 1], atol=1e-6)  # a y-up tile stood up
    with pytest.raises(ValueError):
        pose_matrix("1 2 3")


def test_a_world_places_every_collision_of_its_tiles() -> None:
    placements = world_placements(WORLD)
    assert [p.model for p in placements] == ["tile", "tile", "artifact"]
    collisions = model_collisions(TILE_SDF)
    assert len(collisions) == 2 and collisions[0].mesh_uri == "model://tile/meshes/tile.obj"
    cube = trimesh.creation.box(extents=(1, 1, 1))
    v, f = assemble(in_section(placements, np.array([0, -5, -10]), np.array([40, 5, 5]))[:2],
                    lambda model: collisions, lambda uri: (np.asarray(cube.vertices), np.asarray(cube.faces)))
    assert len(f) == 2 * (12 + 12)
    first = v[:8]  # tile a's mesh: scaled 2 in x, at x = 10
    assert np.allclose(first.min(axis=0), [9, -0.5, -0.5]) and np.allclose(first.max(axis=0), [11, 0.5, 0.5])
    second = v[16:24]  # tile b's mesh, turned 90 degrees: its 2 m now lies along y
    assert np.allclose(second.max(axis=0) - second.min(axis=0), [1, 2, 1], atol=1e-4)


def test_a_bad_world_is_one_clear_error() -> None:
    with pytest.raises(UserError, match="not a readable SDF world"):
        world_placements("<sdf><world>", "broken.world")


def _git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, text=True).stdout.strip()


def test_a_corpus_world_is_built_from_a_clone(tmp_path: Path, monkeypatch) -> None:
    repo = tmp_path / "repo"
    (repo / "models" / "tile" / "meshes").mkdir(parents=True)
    tube = trimesh.creation.box(extents=(8, 4, 3))  # a closed room stands in for a tile's walls
    tube.export(repo / "models" / "tile" / "meshes" / "tile.obj")
    (repo / "models" / "tile" / "model.sdf").write_text(TILE_SDF.replace("<scale>2 1 1</scale>", ""))
    (repo / "worlds").mkdir()
    (repo / "worlds" / "w.world").write_text(WORLD)
    (repo / "LICENSE").write_text("Example licence text")
    _git(repo, "init", "-q")
    _git(repo, "add", ".")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@example.org", "commit", "-q", "-m", "tiles")
    commit = _git(repo, "rev-parse", "HEAD")
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    (corpus / "corpus.yaml").write_text(yaml.safe_dump({"meshes": {"two-rooms": {
        "description": "two rooms", "source": {"repo": "example/tiles", "commit": commit, "licence": "CC BY 4.0",
                                              "licence_file": "LICENSE", "files": ["worlds/w.world"]},
        "build": {"kind": "sdf-world", "world": "worlds/w.world", "models": "models", "models_pattern": "tile"},
        "start": [10, 0, 0]}}}))
    (corpus / "splits.yaml").write_text(yaml.safe_dump({"tune": [], "report": ["two-rooms"]}))
    monkeypatch.setenv("EXPLORER_CORPUS", str(corpus / "corpus.yaml"))
    monkeypatch.delenv("EXPLORER_CORPUS_DIR", raising=False)
    results = build_corpus(git_dirs={"example/tiles": repo / ".git"})
    assert results["two-rooms"].scene_yaml == corpus / "built" / "two-rooms" / "scene.yaml"
    licence = (corpus / "built" / "two-rooms" / "LICENSE.txt").read_text()
    assert "CC BY 4.0" in licence and commit in licence and "Example licence text" in licence
    scene = load_scene("corpus:two-rooms")
    assert scene.name == "two-rooms" and "CC BY 4.0" in scene.description
    assert len(scene.faces) == 2 * (12 + 12)  # two tiles, each a room and a floor box; the artifact is left out
