"""The results store: keyed rows written atomically, read back whole, compacted without loss."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import pytest

from explorer.bench.store import ResultsStore, code_version, mission_key, source_hash
from explorer.bench.sweep import MissionJob, SweepSpec
from explorer.errors import UserError

JOB = MissionJob("mine", "frontier", "0.4", 3)


def _row(key: str, status: str = "ok", coverage: float | None = 0.5, finished_at: float = 1.0) -> dict:
    return {"key": key, "code_version": code_version(), "scene": "mine", "strategy": "frontier", "budget": "0.4",
            "label": "mine 0.4", "seed": 3, "status": status, "coverage": coverage, "finished_at": finished_at,
            "returned_home": True, "attempts": 1}


def test_the_key_changes_with_each_of_its_parts() -> None:
    base = mission_key(JOB, "h1")
    assert base == mission_key(JOB, "h1")
    others = {mission_key(MissionJob("mine-loops", "frontier", "0.4", 3), "h1"),
              mission_key(MissionJob("mine", "semantic", "0.4", 3), "h1"),
              mission_key(MissionJob("mine", "frontier", "0.6", 3), "h1"),
              mission_key(MissionJob("mine", "frontier", "0.4", 4), "h1"),
              mission_key(JOB, "h2"), mission_key(JOB, "h1", version="0.0.1+src.000000000000")}
    assert base not in others and len(others) == 6
    assert code_version().endswith(source_hash()[:12])


def test_rows_curves_and_recordings_come_back(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path / "s")
    curve = {"curve_time_s": [0.0, 2.0], "curve_coverage": [0.1, 0.3], "track_t": [0.0, 1.0],
             "track_x": [0.0, 1.0], "track_y": [0.0, 0.0], "track_z": [1.3, 1.3]}
    recording = gzip.compress(b'{"kind": "status", "time_s": 0.0}\n')
    store.write_mission(_row("a"), curve, recording)
    store.write_mission(_row("b", status="failed", coverage=None))
    assert store.statuses() == {"a": "ok", "b": "failed"}
    assert store.curves()["a"]["curve_coverage"] == [0.1, 0.3]
    assert store.recording("a") == [{"kind": "status", "time_s": 0.0}]
    assert not list((tmp_path / "s").rglob(".tmp-*"))


def test_a_key_written_again_keeps_its_latest_row_through_compaction(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path)
    for i in range(5):
        store.write_mission(_row(f"k{i}", finished_at=1.0))
    store.write_mission(_row("k0", coverage=0.9, finished_at=2.0))
    store.compact()
    files = list((tmp_path / "missions").glob("*.parquet"))
    assert len(files) == 1 and files[0].name.startswith("chunk-")
    store.write_mission(_row("k1", coverage=0.7, finished_at=3.0))
    rows = {r["key"]: r for r in store.rows()}
    assert len(rows) == 5 and rows["k0"]["coverage"] == 0.9 and rows["k1"]["coverage"] == 0.7
    store.compact()
    assert {r["key"]: r["coverage"] for r in store.rows()} == {k: r["coverage"] for k, r in rows.items()}


def test_a_half_written_file_is_not_a_row(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path)
    store.write_mission(_row("a"))
    (tmp_path / "missions" / ".tmp-deadbeef.parquet").write_bytes(b"PAR1 cut short")
    assert list(store.statuses()) == ["a"]


def test_the_sweep_is_recorded_for_resume(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path)
    with pytest.raises(UserError, match="holds no sweep to resume"):
        store.last_sweep()
    spec = SweepSpec(strategies=("frontier",), seeds=(0, 1), scenes=("mine",), budgets=("none", "0.4"))
    store.record_sweep(spec, "ray")
    assert ResultsStore(tmp_path).last_sweep() == spec
    (tmp_path / "store.json").write_text(json.dumps({"format": 99}))
    with pytest.raises(UserError, match="another format"):
        store.meta()


def test_oracles_are_kept_by_scene(tmp_path: Path) -> None:
    store = ResultsStore(tmp_path)
    store.write_oracle("mine", "h", {"tour_m": 10.0}, 1.5)
    store.write_oracle("corridor", "h2", None, 1.0)
    assert store.oracles()["mine"]["record"] == {"tour_m": 10.0}
    assert store.oracles()["corridor"]["record"] is None
