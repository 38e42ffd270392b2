"""A small real results store for the Bench page's tests: two corridor missions flown in this process
(deterministic think time, through the sweep's own mission function) and one stored as failed."""

from __future__ import annotations

from pathlib import Path

from explorer.bench.fly import failed_outcome, fly_mission, prepare_scene
from explorer.bench.scene_ref import resolve
from explorer.bench.store import ResultsStore
from explorer.bench.sweep import MissionJob

_MADE: dict[str, Path] = {}


def make_store(folder: Path) -> ResultsStore:
    """`folder` holds a store: corridor frontier and nearest (seed 0, no budget) and a failed mission."""
    store = ResultsStore(folder)
    ref, payload = resolve("corridor")
    truth, prep = prepare_scene(ref, payload)
    store.write_oracle(ref.name, ref.content_hash, prep.oracle, prep.max_speed_mps)
    for strategy in ("frontier", "nearest"):
        outcome = fly_mission(MissionJob("corridor", strategy, "none", 0), ref, truth, prep, "pool", payload)
        store.write_mission(outcome.row, outcome.curve, outcome.recording)
    failed = failed_outcome(MissionJob("corridor", "semantic", "none", 0), ref, "pool", "RuntimeError: lost node", 2)
    store.write_mission(failed.row)
    from explorer.bench.sweep import SweepSpec

    store.record_sweep(SweepSpec(strategies=("frontier", "nearest", "semantic"), scenes=("corridor",)), "pool")
    return store
