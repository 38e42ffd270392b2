"""The two ways a sweep's missions are scheduled: Ray tasks (`ray`, the default: a local Ray started
for the sweep, or a cluster by address) and a plain process pool (`pool`: one fresh process per
mission, as the bench always did; kept to measure Ray against).

Both fly `explorer.bench.fly.fly_mission`; both retry a failed mission once and then hand a failed
outcome on; both call `on_outcome` in the driver for every mission as it finishes. On Ray, each
scene's ground truth and oracle tour are computed once, by a task, and every mission of the scene
reads them from the object store; a mesh scene's files are put there once by the driver.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import traceback
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from explorer.bench.fly import MissionOutcome, ScenePrep, failed_outcome, fly_mission, prepare_scene
from explorer.bench.scene_ref import SceneRef
from explorer.bench.store import code_version
from explorer.bench.sweep import MissionJob
from explorer.errors import UserError
from explorer.log import get_logger

log = get_logger(__name__)

BACKENDS = ("ray", "pool")
ATTEMPTS = 2  # a failed mission is flown once more, then stored as failed
LOCAL_OBJECT_STORE_BYTES = 1024**3  # a local Ray's object store: ground truths of a few large scenes


@dataclass(frozen=True)
class Work:
    """A sweep's missions to fly: each job with its scene's ref, the mesh scenes' files by content hash."""

    jobs: list[tuple[MissionJob, SceneRef]]
    payloads: dict[str, dict[str, bytes]]


OnOutcome = Callable[[MissionOutcome], None]
OnPrep = Callable[[SceneRef, ScenePrep], None]


def _check_code(expected: str) -> None:
    if code_version() != expected:
        import socket

        raise UserError(f"node {socket.gethostname()} runs code {code_version()}, the driver {expected}: install the "
                        "same checkout on every node")


def _ray_prepare(ref: SceneRef, payload: dict[str, bytes] | None, expected: str):
    _check_code(expected)
    return prepare_scene(ref, payload)


def _ray_fly(job: MissionJob, ref: SceneRef, payload, truth, prep: ScenePrep, expected: str) -> MissionOutcome:
    import ray

    _check_code(expected)
    outcome = fly_mission(job, ref, truth, prep, "ray", payload)
    node = ray.get_runtime_context().get_node_id()
    outcome.row["worker"] = f"{outcome.row['worker']}/{node[:8]}"  # host and Ray node: two nodes may share a host
    return outcome


def ray_address(address: str | None) -> str | None:
    """The cluster to use: `--address`, else RAY_ADDRESS, else None (a local Ray for this sweep)."""
    return address or os.environ.get("RAY_ADDRESS") or None


def start_ray(address: str | None, workers: int) -> None:
    """Connect to the cluster at `address`, or start a local Ray of `workers` CPUs (no dashboard,
    warnings only). A cluster that cannot be reached is a UserError naming the address."""
    import ray

    quiet: dict[str, Any] = {"include_dashboard": False, "logging_level": logging.WARNING, "log_to_driver": False,
             "configure_logging": True}
    os.environ.setdefault("RAY_DEDUP_LOGS", "1")
    try:
        if address:
            ray.init(address=address, **quiet)
        else:
            ray.init(address="local", num_cpus=workers, object_store_memory=LOCAL_OBJECT_STORE_BYTES, **quiet)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        raise UserError(f"--address: cannot use the Ray cluster at {address or 'a new local Ray'}: "
                        f"{str(exc).splitlines()[0][:200]}") from None


def run_ray(work: Work, workers: int, address: str | None, on_outcome: OnOutcome, on_prep: OnPrep) -> None:
    """Fly `work` as Ray tasks, at most a few per CPU in flight (so a stopped sweep has little lost)."""
    import ray

    start_ray(address, workers)
    try:
        _run_ray(work, workers, on_outcome, on_prep, ray)
    finally:
        ray.shutdown()


def _run_ray(work: Work, workers: int, on_outcome: OnOutcome, on_prep: OnPrep, ray) -> None:
    expected = code_version()
    prepare = ray.remote(num_cpus=1, num_returns=2, max_retries=1)(_ray_prepare)
    fly = ray.remote(num_cpus=1, max_retries=0)(_ray_fly)
    refs = {ref.content_hash: ref for _, ref in work.jobs}
    payloads = {h: ray.put(p) for h, p in work.payloads.items() if h in refs}
    shared = {h: prepare.remote(ref, payloads.get(h), expected) for h, ref in refs.items()}
    for h, (_, prep_ref) in shared.items():
        try:
            on_prep(refs[h], ray.get(prep_ref))
        except Exception as exc:  # the scene's missions fail through their argument, and are stored
            log.warning("scene %s: %s", refs[h].name, str(exc).splitlines()[-1][:200])
    cpus = max(1, int(ray.cluster_resources().get("CPU", workers)))
    window = 2 * cpus
    queue = deque((job, ref, 1) for job, ref in work.jobs)
    pending: dict = {}
    try:
        while queue or pending:
            while queue and len(pending) < window:
                job, ref, attempt = queue.popleft()
                truth, prep = shared[ref.content_hash]
                task = fly.remote(job, ref, payloads.get(ref.content_hash), truth, prep, expected)
                pending[task] = (job, ref, attempt)
            done, _ = ray.wait(list(pending), num_returns=1)
            for task in done:
                job, ref, attempt = pending.pop(task)
                try:
                    on_outcome(ray.get(task))
                except ray.exceptions.RayError as exc:
                    if _interrupted(exc):  # Ctrl+C reached the worker too: not the mission's failure
                        queue.appendleft((job, ref, attempt))
                    elif attempt < ATTEMPTS:
                        _retrying(job, _error_text(exc))
                        queue.appendleft((job, ref, attempt + 1))
                    else:
                        on_outcome(failed_outcome(job, ref, "ray", _error_text(exc), attempt))
    finally:
        for task in pending:
            ray.cancel(task, force=True)


def _interrupted(exc: BaseException) -> bool:
    """A task stopped by a signal or a cancel rather than failed by its mission."""
    import ray

    return isinstance(exc, ray.exceptions.TaskCancelledError) or isinstance(getattr(exc, "cause", None),
                                                                           KeyboardInterrupt)


def _error_text(exc: BaseException) -> str:
    cause = getattr(exc, "cause", None)
    if isinstance(cause, BaseException):
        return f"{type(cause).__name__}: {cause}"
    return f"{type(exc).__name__}: {str(exc).strip().splitlines()[-1] if str(exc).strip() else ''}"


def _retrying(job: MissionJob, error: str) -> None:
    log.warning("%s/%s/%s/seed%d failed (%s); flying it once more", job.scene, job.strategy, job.budget, job.seed,
                error[:200])


def _pool_fly(item: tuple[MissionJob, SceneRef, dict[str, bytes] | None, int]
              ) -> tuple[MissionJob, SceneRef, int, MissionOutcome | str]:
    """A pool process's mission: ground truth and oracle come from the disk caches the driver filled."""
    job, ref, payload, attempt = item
    try:
        truth, prep = prepare_scene(ref, payload)
        return job, ref, attempt, fly_mission(job, ref, truth, prep, "pool", payload)
    except Exception as exc:  # stored as the mission's failure, not raised in the driver
        return job, ref, attempt, f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}"


def run_pool(work: Work, workers: int, on_outcome: OnOutcome, on_prep: OnPrep) -> None:
    """Fly `work` in a spawn pool, one fresh process per mission (each pays the start-up a user's
    `explorer run` pays, and none inherits another's memory). The driver prepares every scene first,
    so the workers find ground truth and oracle in the disk caches."""
    refs = {ref.content_hash: ref for _, ref in work.jobs}
    for h, ref in refs.items():
        try:
            on_prep(ref, prepare_scene(ref, work.payloads.get(h))[1])
        except UserError as exc:
            log.warning("scene %s: %s", ref.name, exc)
    todo = [(job, ref, work.payloads.get(ref.content_hash), 1) for job, ref in work.jobs]
    with multiprocessing.get_context("spawn").Pool(max(1, workers), maxtasksperchild=1) as pool:
        while todo:
            retry: list = []
            for job, ref, attempt, result in pool.imap_unordered(_pool_fly, todo):
                if isinstance(result, MissionOutcome):
                    on_outcome(result)
                elif attempt < ATTEMPTS:
                    _retrying(job, result.strip().splitlines()[0])
                    retry.append((job, ref, work.payloads.get(ref.content_hash), attempt + 1))
                else:
                    on_outcome(failed_outcome(job, ref, "pool", result.strip().splitlines()[0], attempt))
            todo = retry
