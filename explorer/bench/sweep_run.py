"""Running a sweep into a results store: what is flown, what is skipped, what is stored.

The driver resolves every scene once (a scene that cannot be found stops the sweep before anything
flies), keys every mission, skips the keys the store has (done, and failed unless `retry_failed`),
notes the sweep in the store and hands the rest to a backend. Every outcome is written as it arrives;
Ctrl+C (KeyboardInterrupt) stops the backend, compacts what was written and is raised again.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from explorer.bench.fly import MissionOutcome, ScenePrep
from explorer.bench.progress import ProgressView, SweepProgress
from explorer.bench.runners import BACKENDS, Work, ray_address, run_pool, run_ray
from explorer.bench.scene_ref import SceneRef, resolve
from explorer.bench.store import ResultsStore, mission_key
from explorer.bench.sweep import MissionJob, SweepSpec, check_size
from explorer.errors import UserError


@dataclass(frozen=True)
class SweepOptions:
    """How to run a sweep: `backend` ray or pool; `workers`: a local Ray's CPUs or the pool's processes;
    `address`: a Ray cluster (None: RAY_ADDRESS, else a local Ray); `max_missions`: refuse more."""

    backend: str = "ray"
    workers: int = 1
    address: str | None = None
    max_missions: int = 2000
    retry_failed: bool = False


def plan(spec: SweepSpec, store: ResultsStore, options: SweepOptions) -> tuple[Work, int]:
    """The missions still to fly (with their scenes' refs and files) and how many the store has."""
    jobs = spec.missions()
    check_size(jobs, options.max_missions)
    refs: dict[str, SceneRef] = {}
    payloads: dict[str, dict[str, bytes]] = {}
    for name in dict.fromkeys(job.scene for job in jobs):
        ref, payload = resolve(name)
        refs[name] = ref
        if payload is not None:
            payloads[ref.content_hash] = payload
    statuses = store.statuses()
    todo: list[tuple[MissionJob, SceneRef]] = []
    for job in jobs:
        status = statuses.get(mission_key(job, refs[job.scene].content_hash))
        if status == "ok" or (status == "failed" and not options.retry_failed):
            continue
        todo.append((job, refs[job.scene]))
    return Work(todo, payloads), len(jobs) - len(todo)


def run_sweep(spec: SweepSpec, store: ResultsStore, options: SweepOptions,
              view: Callable[[SweepProgress], ProgressView] | None = None) -> SweepProgress:
    """Fly `spec` into `store` (see the module docstring); returns the run's counts."""
    if options.backend not in BACKENDS:
        raise UserError(f"--backend: expected one of {', '.join(BACKENDS)}, got {options.backend!r}")
    work, skipped = plan(spec, store, options)
    progress = SweepProgress(total=len(work.jobs) + skipped, skipped=skipped)
    store.record_sweep(spec, options.backend)
    shown = view(progress) if view else None

    def on_outcome(outcome: MissionOutcome) -> None:
        store.write_mission(outcome.row, outcome.curve, outcome.recording)
        row = outcome.row
        progress.record(f"{row['scene']}/{row['strategy']}/{row['budget']}/seed{row['seed']}", not outcome.failed)
        if shown:
            shown.update(progress)

    def on_prep(ref: SceneRef, prep: ScenePrep) -> None:
        store.write_oracle(ref.name, ref.content_hash, prep.oracle, prep.max_speed_mps)

    event = "end"
    try:
        if work.jobs:
            if options.backend == "ray":
                run_ray(work, options.workers, ray_address(options.address), on_outcome, on_prep)
            else:
                run_pool(work, options.workers, on_outcome, on_prep)
    except KeyboardInterrupt:
        event = "interrupted"
        raise
    finally:
        store.compact()
        if shown:
            shown.close(progress, event)
    return progress
