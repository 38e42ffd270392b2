"""Whole-mission speed, side by side: the real-time factor (`speedup_vs_real_time` = simulated
exploration time / wall time) and the thinking share (frontier + reasoning + planning time over the
simulated time) of the semantic strategy, for the code of git commit `--before` and the working tree.

Each mission runs in its own fresh process (start-up, numba's cache load and the ground-truth cache
count as a user would meet them), old and new alternating run by run so that the load
of a shared machine hits both alike. The old code is `git archive`d into /tmp once (kept, so numba's
compiled-kernel cache survives between runs); `--warmup` runs one mission of each first, unrecorded
(numba compiles, the ground-truth disk cache is filled). Prints per job the medians and the ratios
(new / old) as JSON, and the behaviour metrics of both (coverage, t90, planner calls, regions ...),
which should agree: the change is meant to make the same mission faster, not a different one.

    .venv/bin/python benchmarks/bench_mission_speed.py --before main --runs 3
    .venv/bin/python benchmarks/bench_mission_speed.py --jobs mine:problem-4:0,mine-loops:problem-5:1 --runs 1 \
        --think-time 0
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

from git_tree import revision_tree  # benchmarks/git_tree.py (this script's folder)

REPO = Path(__file__).resolve().parents[1]
BEHAVIOUR = ("coverage", "t90_s", "planner_calls", "scans", "regions_explored", "regions_discovered",
             "returned_home", "entered_hazard", "regions_explored_twice", "end_reason", "trajectory_digest")
TIMING = ("speedup_vs_real_time", "thinking_share", "wall_time_s", "exploration_time_s", "frontier_time_s",
          "reasoning_time_s", "planning_time_s", "cpu_s")
ONE_MISSION = """
import hashlib, json, os, sys, time
from explorer.mission import Mission, MissionConfig
from explorer.scene import load_scene
scene_name, preset, seed = sys.argv[1], sys.argv[2], int(sys.argv[3])
think = None if sys.argv[4] == "measured" else float(sys.argv[4])
scene = load_scene(scene_name)
budget = scene.missions[preset].budget_s if preset in scene.missions else None
config = MissionConfig(strategy="semantic", budget_s=budget, seed=seed, think_time_s=think)
mission = Mission(scene, config, preset=preset)
cpu0 = time.process_time()
for _ in mission.run():
    pass
out = mission.metrics().to_dict()
out.pop("coverage_curve", None)
out["cpu_s"] = time.process_time() - cpu0
out["load1"] = os.getloadavg()[0]
out["trajectory_digest"] = hashlib.blake2b(mission.trajectory.round(6).tobytes(), digest_size=8).hexdigest()
print("METRICS " + json.dumps(out))
"""


def run_mission(tree: Path, scene: str, preset: str, seed: int, think: str = "measured") -> dict:
    """One mission of the code in `tree`, in a fresh interpreter; its metrics. `think`: "measured" (the
    clock pays the measured compute time, as missions run) or fixed seconds per decision (then the
    simulated timeline no longer depends on the machine, and two codes that decide alike fly the same
    trajectory: `trajectory_digest` is equal)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    proc = subprocess.run([sys.executable, "-c", ONE_MISSION, scene, preset, str(seed), think],
                          capture_output=True, text=True, env=env, cwd=str(tree), check=False)
    for line in proc.stdout.splitlines():
        if line.startswith("METRICS "):
            return json.loads(line[len("METRICS "):])
    raise RuntimeError(f"mission {scene} {preset} seed {seed} in {tree} failed:\n{proc.stderr[-3000:]}")


def summarise(runs: list[dict]) -> dict:
    out = {f"median_{k}": statistics.median(r[k] for r in runs) for k in TIMING}
    out["behaviour"] = [{k: r[k] for k in BEHAVIOUR} for r in runs]
    out["load1"] = [round(r["load1"], 2) for r in runs]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--before", default="main", help="git commit of the old code")
    ap.add_argument("--jobs", default="mine:problem-1:0", help="scene:preset:seed, comma-separated")
    ap.add_argument("--runs", type=int, default=3, help="missions per job and code path")
    ap.add_argument("--warmup", action="store_true", help="one unrecorded mission of each code path first")
    ap.add_argument("--think-time", default="measured",
                    help="'measured' or fixed seconds per decision (0: compare trajectories exactly)")
    args = ap.parse_args()
    trees = {"old": revision_tree(args.before, "bench_mission_speed"), "new": REPO}
    jobs = [(s, p, int(k)) for s, p, k in (j.split(":") for j in args.jobs.split(","))]
    if args.warmup:
        for tree in trees.values():
            run_mission(tree, *jobs[0])
    report = {"before": args.before, "load_start": os.getloadavg()[0], "jobs": {}}
    for scene, preset, seed in jobs:
        runs: dict[str, list[dict]] = {"old": [], "new": []}
        for i in range(args.runs):
            order = ("old", "new") if i % 2 == 0 else ("new", "old")
            for name in order:
                runs[name].append(run_mission(trees[name], scene, preset, seed, args.think_time))
        old, new = summarise(runs["old"]), summarise(runs["new"])
        ratios = {k: new[f"median_{k}"] / old[f"median_{k}"] for k in TIMING if old[f"median_{k}"]}
        report["jobs"][f"{scene}:{preset}:{seed}"] = {"old": old, "new": new, "new_over_old": ratios}
    report["load_end"] = os.getloadavg()[0]
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
