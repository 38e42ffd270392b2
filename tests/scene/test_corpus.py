"""The corpus catalogue and its splits: sources and licences named, splits apart, corpus:NAME loads."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from explorer.cli import main
from explorer.errors import UnknownNameError, UserError
from explorer.scene import load_scene
from explorer.scene.corpus import load_catalogue, load_splits, split_names


def test_every_mesh_scene_names_its_source_and_licence() -> None:
    entries = load_catalogue()
    meshes = [e for e in entries.values() if e.kind == "mesh"]
    assert len(meshes) >= 4
    for entry in meshes:
        source = entry.spec["source"]
        assert re.fullmatch(r"[\w.-]+/[\w.-]+", source["repo"]) and re.fullmatch(r"[0-9a-f]{40}", source["commit"])
        assert source["licence"] and entry.description
    generated = [e for e in entries.values() if e.kind == "generated"]
    assert len(generated) >= 10 and {e.size for e in generated} == {"small", "medium", "large"}


def test_the_splits_are_apart_and_about_a_third_is_for_tuning() -> None:
    splits = load_splits()
    tune, report = set(splits["tune"]), set(splits["report"])
    assert not tune & report and tune | report == set(load_catalogue())
    assert 0.25 <= len(tune) / (len(tune) + len(report)) <= 0.4
    for split in (tune, report):  # each split holds scans or tiles and generated mines
        assert any(n.startswith("gen-") for n in split) and any(not n.startswith("gen-") for n in split)
    assert split_names("all") == list(load_catalogue())
    with pytest.raises(UserError, match="--split"):
        split_names("train")


def test_a_generated_corpus_scene_is_written_on_demand(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("EXPLORER_CORPUS_DIR", str(tmp_path))
    scene = load_scene("corpus:gen-small-101")
    assert scene.name == "gen-small-101" and (tmp_path / "gen-small-101" / "scene.yaml").is_file()
    assert load_scene("corpus:gen-small-101").faces.shape == scene.faces.shape


def test_unknown_and_unfetched_corpus_scenes_say_what_to_do(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.setenv("EXPLORER_CORPUS_DIR", str(tmp_path))
    with pytest.raises(UnknownNameError):
        load_scene("corpus:no-such-scene")
    with pytest.raises(UserError, match="not fetched yet: run `python scripts/fetch_corpus.py lava-tube-indian`"):
        load_scene("corpus:lava-tube-indian")
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    assert "corpus:lava-tube-indian" in out and "[not fetched]" in out and "corpus:gen-large-301" in out


def test_fetch_script_smoke(capsys) -> None:
    import runpy

    script = runpy.run_path(str(Path(__file__).resolve().parents[2] / "scripts" / "fetch_corpus.py"))
    assert script["main"](["--git", "no-equals-sign"]) == 2
    assert "--git: expected OWNER/NAME=DIR" in capsys.readouterr().err
    assert script["main"](["gen-small-101"]) == 2  # generated, not fetched
    assert "is not a mesh scene of the corpus" in capsys.readouterr().err
