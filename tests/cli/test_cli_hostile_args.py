"""Bad command-line values are refused while the arguments are read: one line on stderr, exit 2, no
traceback, before a scene is meshed or a mission flies; JSON output is always JSON."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from explorer.cli import main
from explorer.cli.args import dumps, write_json


def _refused(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


@pytest.fixture
def no_flight(monkeypatch):
    """Any mission that starts fails the test: every refusal must come before the flight."""
    import explorer.cli.run_cmds as run_cmds

    def fly(*args, **kwargs):
        raise AssertionError("the mission was started")

    monkeypatch.setattr(run_cmds, "Mission", fly)
    monkeypatch.setattr(run_cmds, "load_scene", fly)


@pytest.mark.parametrize(("args", "named"), [
    (["--seed", "-1"], "--seed"),
    (["--seed", "9" * 400], "--seed"),
    (["--seed", "1.5"], "--seed"),
    (["--budget", "inf"], "--budget"),
    (["--budget", "nan"], "--budget"),
    (["--budget", "0"], "--budget"),
    (["--think-time", "-0.1"], "--think-time"),
    (["--record", "/proc/x"], "--record"),
    (["--json", "/nonexistent/x.json"], "--json"),
    (["--strategy", "random"], "--strategy"),
])
def test_run_refuses_bad_values_before_the_mission_flies(capsys, no_flight, args, named):
    err = _refused(capsys, ["run", "corridor", *args])
    assert f"argument {named}" in err


def test_run_refuses_a_file_given_as_the_record_folder(capsys, no_flight, tmp_path):
    existing = tmp_path / "notes.txt"
    existing.write_text("mine")
    err = _refused(capsys, ["run", "corridor", "--record", str(existing)])
    assert "is a file, not a folder" in err
    assert existing.read_text() == "mine"


def test_run_refuses_a_folder_given_as_the_json_file(capsys, no_flight, tmp_path):
    assert "is a folder" in _refused(capsys, ["run", "corridor", "--json", str(tmp_path)])


def test_json_to_a_missing_folder_creates_nothing(capsys, no_flight, tmp_path):
    target = tmp_path / "missing" / "deeper" / "x.json"
    assert "does not exist" in _refused(capsys, ["run", "corridor", "--json", str(target)])
    assert not (tmp_path / "missing").exists()


def test_an_unknown_planner_is_refused_before_the_scene_loads(capsys, no_flight):
    assert main(["run", "corridor", "--planner", "Nope"]) == 2
    err = capsys.readouterr().err
    assert "planner" in err and len(err.strip().splitlines()) == 1


def test_usage_errors_are_one_line(capsys):
    for argv in (["run"], ["nonsense"], ["scene", "info"], ["scenes", "--colour"], ["serve", "--port", "99999"],
                 ["scene", "info", "corridor", "--resolution", "0"], ["bench", "--jobs", "0"]):
        _refused(capsys, argv)


def test_scenes_lists_as_json(capsys):
    assert main(["scenes", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    names = {item["name"] for item in listing}
    assert {"corridor", "tjunction", "mine", "mine-loops"} <= names
    assert all(isinstance(item["description"], str) for item in listing)


def test_json_output_never_holds_infinity_or_nan(tmp_path: Path):
    value = {"budget_s": math.inf, "curve": [[0.0, math.nan], (1.0, -math.inf)], "ok": 1.5}
    text = dumps(value)
    assert "Infinity" not in text and "NaN" not in text
    assert json.loads(text) == {"budget_s": None, "curve": [[0.0, None], [1.0, None]], "ok": 1.5}
    write_json(tmp_path / "m.json", value)
    assert json.loads((tmp_path / "m.json").read_text())["budget_s"] is None


def test_a_resolution_too_fine_for_the_scene_is_refused_before_the_ground_truth(capsys):
    assert main(["scene", "info", "mine", "--resolution", "0.01"]) == 2
    err = capsys.readouterr().err
    assert "--resolution" in err and "max_truth_voxels" in err
