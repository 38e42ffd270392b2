"""The benchmark of the paper's Table I and Figures 7-8: Problems 1-5 flown with every strategy on the
same scenes, seeds, sensor and planner. Missions run in worker processes (`jobs`), each one whole."""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from explorer.mission.config import STRATEGIES, MissionConfig
from explorer.mission.metrics import Metrics
from explorer.oracle import OracleTour

PROBLEMS: tuple[tuple[str, str], ...] = (
    ("mine", "problem-1"),
    ("mine", "problem-2"),
    ("mine", "problem-3"),
    ("mine", "problem-4"),
    ("mine-loops", "problem-5"),
)


@dataclass(frozen=True)
class BenchSpec:
    strategies: tuple[str, ...] = STRATEGIES
    seeds: int = 1
    problems: tuple[str, ...] = ()  # empty = all of PROBLEMS

    def missions(self) -> list[tuple[str, str, str, int]]:
        chosen = [p for p in PROBLEMS if not self.problems or p[1] in self.problems]
        return [(scene, preset, strategy, seed) for scene, preset in chosen for strategy in self.strategies
                for seed in range(self.seeds)]


def fly_one(job: tuple[str, str, str, int]) -> Metrics:
    """One whole mission; the worker's entry point."""
    from explorer.mission.mission import Mission
    from explorer.scene import load_scene

    scene_name, preset, strategy, seed = job
    scene = load_scene(scene_name)
    budget = scene.budget_for(preset)
    mission = Mission(scene, MissionConfig(strategy=strategy, budget_s=budget, seed=seed), preset=preset)
    for _ in mission.run():
        pass
    return mission.metrics()


def oracle_tours(spec: BenchSpec) -> dict[str, OracleTour | None]:
    """The oracle's tour of every scene the benchmark flies, by scene name. Computed before the
    missions, they are on disk when each mission's scoring asks for them."""
    from explorer.oracle import compute_oracle
    from explorer.scene import load_scene

    tours: dict[str, OracleTour | None] = {}
    for scene_name in dict.fromkeys(job[0] for job in spec.missions()):
        scene = load_scene(scene_name)
        tours[scene.name] = compute_oracle(scene)
    return tours


def run_bench(spec: BenchSpec, jobs: int = 1, progress: Callable[[Metrics], None] | None = None) -> list[Metrics]:
    todo = spec.missions()
    results: list[Metrics] = []

    def collect(outcomes: Iterable[Metrics]) -> None:
        for m in outcomes:
            results.append(m)
            if progress:
                progress(m)

    if len(todo) > 1:
        # One fresh process per mission, even with one job: each mission's wall time then includes
        # the start-up a user's `explorer run` pays, and no mission inherits another's memory.
        with multiprocessing.get_context("spawn").Pool(max(1, jobs), maxtasksperchild=1) as pool:
            collect(pool.imap(fly_one, todo))
    else:
        collect(map(fly_one, todo))
    return results
