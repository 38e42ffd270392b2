"""Scene references: what a remote worker rebuilds a sweep's scene from."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from explorer.bench import scene_ref
from explorer.bench.scene_ref import SceneRef, rebuild, resolve
from explorer.errors import UserError
from explorer.scene import load_scene
from explorer.scene.importer import import_mesh


def test_a_bundled_scene_travels_by_name_and_is_checked() -> None:
    ref, payload = resolve("tjunction")
    assert ref.kind == "bundled" and payload is None
    assert np.array_equal(rebuild(ref).vertices, load_scene("tjunction").vertices)
    other = SceneRef("tjunction", "bundled", "0" * 32)
    with pytest.raises(UserError, match="differs from the driver's"):
        rebuild(other)


def test_a_generated_mine_travels_by_size_and_seed() -> None:
    ref, payload = resolve("gen:small:5")
    assert (ref.kind, ref.size, ref.seed, payload) == ("generated", "small", 5, None)
    scene_ref._MEMO.clear()
    scene = rebuild(ref)
    assert scene.name == "generated-small-5" and len(scene.faces) > 0
    corpus, _ = resolve("corpus:gen-small-101")
    assert (corpus.kind, corpus.seed, corpus.scene_name) == ("generated", 101, "gen-small-101")


def test_a_mesh_scene_travels_by_content(tmp_path: Path, monkeypatch) -> None:
    mesh = trimesh.creation.box(extents=(6.0, 4.0, 3.0))
    mesh.apply_translation([3.0, 2.0, 1.5])
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    mesh.export(tmp_path / "room.ply")
    import_mesh(tmp_path / "room.ply", scenes / "room")
    monkeypatch.setenv("EXPLORER_SCENES_DIR", str(scenes))
    monkeypatch.setenv("EXPLORER_CACHE_DIR", str(tmp_path / "cache"))
    ref, payload = resolve("room")
    assert ref.kind == "mesh" and set(payload) == {"scene.yaml", "walls.ply"}
    (scenes / "room" / "walls.ply").unlink()  # the worker has none of the driver's files
    scene_ref._MEMO.clear()
    scene = rebuild(ref, payload)
    assert scene.name == "room" and len(scene.faces) == 12
    assert (tmp_path / "cache" / "bench-scenes" / ref.content_hash / "walls.ply").is_file()
    changed = dict(payload, **{"walls.ply": payload["walls.ply"] + b"\n"})
    assert scene_ref._hash(*(f.encode() + changed[f] for f in sorted(changed))) != ref.content_hash


def test_a_mesh_file_name_cannot_leave_its_folder(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("EXPLORER_CACHE_DIR", str(tmp_path))
    ref = SceneRef("evil", "mesh", "1" * 32, files=("scene.yaml", "../../escape.ply"))
    with pytest.raises(UserError, match="leaves the scene folder"):
        scene_ref.materialise(ref, {"scene.yaml": b"name: evil", "../../escape.ply": b""})
    assert not (tmp_path / "escape.ply").exists()
