"""One mission of a sweep, flown where a backend puts it (a Ray task, a pool process): the same code
for both, so the backends differ only in how they schedule.

`prepare_scene` computes what every mission of a scene shares (its ground truth, for scoring, and its
oracle tour, for the ratios and for budgets given as a fraction of the oracle's time); `fly_mission`
flies one job with them and returns a `MissionOutcome`: the store's row, the coverage curve, the track
and a compact recording (events as JSON lines, gzip, scan point clouds left out).
"""

from __future__ import annotations

import gzip
import json
import socket
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from explorer.bench.scene_ref import SceneRef, rebuild
from explorer.bench.store import METRIC_COLUMNS, code_version, git_describe, mission_key
from explorer.bench.sweep import MissionJob, parse_budget
from explorer.common.jsonable import finite_json
from explorer.errors import UserError
from explorer.sim.ground_truth import GroundTruth


@dataclass
class MissionOutcome:
    """What one mission gives the store. `row`: the store's columns (explorer.bench.store);
    `curve`: the curves table's columns; `recording`: gzip'd JSON lines. A failed mission has only
    the key columns, `status` "failed" and the `error`."""

    row: dict[str, Any]
    curve: dict[str, Any] | None = None
    recording: bytes | None = None

    @property
    def failed(self) -> bool:
        return self.row["status"] != "ok"


@dataclass
class ScenePrep:
    """A scene's shared inputs: `oracle` the tour's record (None: no oracle tour), `max_speed_mps`."""

    oracle: dict | None
    max_speed_mps: float
    scene_name: str
    extra: dict = field(default_factory=dict)


def map_resolution_m() -> float:
    from explorer.mission.policy import MissionPolicy

    return float(MissionPolicy().occupancy.resolution_m)


def prepare_scene(ref: SceneRef, payload: dict[str, bytes] | None = None) -> tuple[GroundTruth, ScenePrep]:
    """Ground truth (at the map's resolution) and oracle tour of `ref`'s scene (both cached on disk)."""
    from explorer.oracle import compute_oracle
    from explorer.sim.ground_truth import compute_ground_truth

    scene = rebuild(ref, payload)
    truth = compute_ground_truth(scene, map_resolution_m())
    tour = compute_oracle(scene, truth=truth)
    return truth, ScenePrep(None if tour is None else tour.to_record(), float(scene.robot.max_speed_mps), scene.name)


def budget_seconds(job: MissionJob, scene, prep: ScenePrep) -> float | None:
    """The flight-time budget (simulated seconds) of `job`; None: the battery alone."""
    from explorer.oracle import OracleTour

    budget = parse_budget(job.budget)
    if budget.kind == "none":
        return None
    if budget.kind == "seconds":
        return budget.value
    if budget.kind == "preset":
        return scene.budget_for(job.budget[len("preset:"):])
    if prep.oracle is None:
        raise UserError(f"budget {job.budget}: scene {job.scene} has no oracle tour to take a fraction of")
    return float(budget.value or 0.0) * OracleTour.from_record(prep.oracle, prep.max_speed_mps).time_s


def key_row(job: MissionJob, ref: SceneRef, backend: str) -> dict[str, Any]:
    """The columns every row has, flown or failed."""
    return {"key": mission_key(job, ref.content_hash), "code_version": code_version(), "git_describe": git_describe(),
            "scene": job.scene, "scene_hash": ref.content_hash, "strategy": job.strategy, "budget": job.budget,
            "preset": job.preset, "label": job.label, "seed": job.seed, "backend": backend,
            "worker": socket.gethostname(), "finished_at": time.time(), "attempts": 1}


def failed_outcome(job: MissionJob, ref: SceneRef, backend: str, error: str, attempts: int) -> MissionOutcome:
    row = key_row(job, ref, backend)
    row.update(status="failed", error=error.strip().splitlines()[-1][:500] if error.strip() else "failed",
               attempts=attempts)
    return MissionOutcome(row)


def _compact(event: Any) -> dict[str, Any]:
    """An event as JSON values, a scan without its point cloud (its size is kept)."""
    from explorer.common.events import ScanEvent

    if isinstance(event, ScanEvent):
        return {"kind": "scan", "time_s": event.time_s, "origin": np.asarray(event.origin).tolist(),
                "points": int(len(event.points)), "vision": event.vision, "gas": event.gas}
    return event.to_dict()


def fly_mission(job: MissionJob, ref: SceneRef, truth: GroundTruth, prep: ScenePrep, backend: str,
                payload: dict[str, bytes] | None = None) -> MissionOutcome:
    """Fly `job` in `ref`'s scene with the shared `truth` and oracle; raises on failure (the backend
    retries once, then stores the failure)."""
    from explorer.bench.corpus_bench import flights_from_events, hazards_entered, pacing_count
    from explorer.common.events import MapUpdateEvent, PlanEvent, StatusEvent
    from explorer.mission.config import MissionConfig
    from explorer.mission.mission import Mission
    from explorer.oracle import remember_oracle

    t0 = time.perf_counter()
    scene = rebuild(ref, payload)
    if prep.oracle is not None:
        remember_oracle(scene, prep.oracle, truth.resolution_m)
    config = MissionConfig(strategy=job.strategy, budget_s=budget_seconds(job, scene, prep), seed=job.seed)
    mission = Mission(scene, config, preset=job.preset, truth=truth)
    lines: list[str] = []
    kept = []
    for event in mission.run():
        lines.append(json.dumps(finite_json(_compact(event)), allow_nan=False))
        if isinstance(event, MapUpdateEvent | PlanEvent | StatusEvent):
            kept.append(event)
    m = mission.metrics()
    values = m.to_dict()
    row = key_row(job, ref, backend)
    row.update({name: values[name] for name, _ in METRIC_COLUMNS if name in values})
    row["frontier_left"] = json.dumps(m.frontier_left)
    row["frontier_reachable_left"] = json.dumps(m.frontier_reachable_left)
    flights = flights_from_events(kept)
    row.update(frontier_voxels_reachable=mission.reachable_frontier(),
               hazards_entered=hazards_entered(mission.trajectory, scene), flights=len(flights),
               pacing_count=pacing_count(flights),
               feasible_m3=float(truth.feasible_free_volume_m3),
               flights_json=json.dumps([[*f.goal, f.time_s, f.gain_m3] for f in flights]),
               budget_s=config.budget_s, scene_name=scene.name, status="ok", error="",
               task_wall_s=time.perf_counter() - t0, finished_at=time.time())
    track = np.asarray(mission.trajectory, dtype=np.float32).reshape(-1, 4)
    curve = {"curve_time_s": [float(t) for t, _ in m.coverage_curve],
             "curve_coverage": [float(c) for _, c in m.coverage_curve],
             "track_t": track[:, 0].tolist(), "track_x": track[:, 1].tolist(), "track_y": track[:, 2].tolist(),
             "track_z": track[:, 3].tolist()}
    recording = gzip.compress(("\n".join(lines) + "\n").encode(), compresslevel=6)
    return MissionOutcome(finite_json(row), curve, recording)
