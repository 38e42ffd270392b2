"""A tiny sweep end to end on a local Ray: missions as tasks into the store, a rerun that skips them,
a mission whose scene a worker cannot rebuild retried once and stored as failed, and a sweep stopped
by Ctrl+C that `--resume` finishes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from explorer.bench.runners import Work, run_pool, run_ray
from explorer.bench.scene_ref import SceneRef
from explorer.bench.store import ResultsStore
from explorer.bench.sweep import MissionJob
from explorer.cli import main

SWEEP = ["--scenes", "corridor", "--strategies", "frontier,nearest", "--seeds", "0-0", "--jobs", "2"]


def _json_lines(text: str) -> list[dict]:
    return [json.loads(line) for line in text.splitlines() if line.startswith("{")]


def test_a_tiny_sweep_on_local_ray_fills_the_store_and_a_rerun_skips_it(tmp_path: Path, capsys) -> None:
    out = tmp_path / "store"
    assert main(["bench", *SWEEP, "--out", str(out), "--json-progress"]) == 0
    lines = _json_lines(capsys.readouterr().out)
    assert lines[-1]["event"] == "end" and lines[-1]["done"] == 2 and lines[-1]["failed"] == 0
    rows = ResultsStore(out).rows()
    assert sorted(r["strategy"] for r in rows) == ["frontier", "nearest"]
    assert all(r["status"] == "ok" and r["backend"] == "ray" and r["coverage"] > 0.9 for r in rows)
    assert all(r["path_over_oracle"] is not None for r in rows)
    curves = ResultsStore(out).curves()
    assert all(len(curves[r["key"]]["track_x"]) > 1 for r in rows)
    assert any(e["kind"] == "end" for e in ResultsStore(out).recording(rows[0]["key"]))
    assert "| corridor none |" in (out / "table.md").read_text()
    assert main(["bench", *SWEEP, "--out", str(out), "--json-progress"]) == 0  # nothing left: no Ray started
    again = _json_lines(capsys.readouterr().out)
    assert again[-1]["skipped"] == 2 and again[-1]["done"] == 0
    report = tmp_path / "report"
    assert main(["bench", "report", str(out), "--out", str(report)]) == 0  # from the store alone
    assert (report / "table.md").read_text() == (out / "table.md").read_text()
    assert (report / "fig7_time.png").is_file() and (report / "coverage_corridor_none.png").is_file()


@pytest.mark.parametrize(("args", "expected"), [
    (["--seeds", "9-2"], "--seeds: '9-2' must run upwards"),
    (["--scenes", "mine", "--budgets", "lots"], "--budgets: 'lots' is not a budget"),
    (["--scenes", "mine", "--seeds", "0-999", "--strategies", "all"], "--max-missions: this sweep is 4000 missions"),
    (["--resume", "--scenes", "mine"], "--resume: goes on with the sweep the store recorded; give no --scenes"),
    (["report"], "the following arguments are required: store"),
])
def test_bad_sweeps_are_one_line_errors_that_fly_nothing(tmp_path: Path, capsys, args, expected) -> None:
    assert main(["bench", "--out", str(tmp_path / "s"), *args]) == 2
    err = capsys.readouterr().err
    assert expected in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "s").exists()


def test_report_of_a_folder_that_is_no_store_is_one_line(tmp_path: Path, capsys) -> None:
    assert main(["bench", "report", str(tmp_path)]) == 2
    assert "not a results store" in capsys.readouterr().err


@pytest.mark.parametrize("backend", ["ray", "pool"])
def test_a_mission_that_fails_twice_is_stored_as_failed(tmp_path: Path, backend: str) -> None:
    # a node whose bundled scene differs from the driver's cannot rebuild it: a real remote failure
    ref = SceneRef("corridor", "bundled", "0" * 32)
    job = MissionJob("corridor", "frontier", "none", 0)
    outcomes = []
    work = Work([(job, ref)], {})
    if backend == "ray":
        run_ray(work, 1, None, outcomes.append, lambda ref, prep: None)
    else:
        run_pool(work, 1, outcomes.append, lambda ref, prep: None)
    assert len(outcomes) == 1 and outcomes[0].failed
    assert outcomes[0].row["attempts"] == 2 and "differs from the driver's" in outcomes[0].row["error"]


@pytest.mark.slow
def test_ctrl_c_leaves_a_store_that_resumes(tmp_path: Path) -> None:
    out = tmp_path / "store"
    # nine missions on one worker: after the first is stored, the other eight take many seconds more
    # (with three, a quiet machine had flown them all before the signal came)
    sweep = ["--scenes", "corridor", "--strategies", "frontier,nearest,semantic", "--seeds", "0-2", "--jobs", "1"]
    cmd = [sys.executable, "-m", "explorer.cli", "bench", *sweep, "--out", str(out), "--json-progress", "--no-report"]
    # the child must get Ctrl+C as a terminal gives it: a process started with SIGINT ignored (as after
    # an in-process Ray, or from a background shell job) inherits that, and Python then never raises
    # KeyboardInterrupt
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ),
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.stdout is not None
    first = json.loads(proc.stdout.readline())  # the first mission is stored: stop the sweep now
    assert first["done"] == 1
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "--resume" in err
    stored = ResultsStore(out).statuses()
    assert 1 <= len(stored) < 9 and set(stored.values()) == {"ok"}
    assert not list(out.rglob(".tmp-*"))
    assert main(["bench", "--resume", "--out", str(out), "--json-progress", "--no-report"]) == 0
    assert len(ResultsStore(out).statuses()) == 9


def test_a_task_stopped_by_ctrl_c_is_flown_again_not_failed() -> None:
    import ray.exceptions

    from explorer.bench.runners import _interrupted

    assert _interrupted(ray.exceptions.TaskCancelledError())
    assert _interrupted(ray.exceptions.RayTaskError("fly", "Traceback ...", KeyboardInterrupt()))
    assert not _interrupted(ray.exceptions.RayTaskError("fly", "Traceback ...", RuntimeError("planner")))
    assert not _interrupted(ray.exceptions.WorkerCrashedError())
