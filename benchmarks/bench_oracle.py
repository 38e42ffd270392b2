"""The oracle's figures and cost per scene: tour length and time, viewpoints, coverage, compute time (wall
and CPU: on a shared machine the CPU seconds are the steadier figure) and peak memory, each scene
computed from scratch in a fresh process with a fresh cache folder (the ground truth in a process of
its own first, timed apart; the oracle's process reads it from the disk cache, as `scene info` does).
Peak memory is that process's high-water mark (imports and ground truth included; with `--bound`, the
LP too, so measure memory without it). `--bound` adds the greedy set cover's size and the linear-programming
lower bound on any cover of the same goal (`explorer.oracle.cover.cover_lower_bound`).

    .venv/bin/python benchmarks/bench_oracle.py --scenes corridor,tjunction,mine,mine-loops \
        --generated small:1-6,medium:1-6 --bound --out /tmp/oracle.json
    .venv/bin/python benchmarks/bench_oracle.py --scenes "" --generated large:1
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def measure_truth(scene_ref: str) -> dict:
    """The scene's ground truth from scratch, written to the disk cache for `measure`."""
    from explorer.scene import load_scene
    from explorer.sim import ground_truth

    scene = load_scene(scene_ref)
    t0 = time.perf_counter()
    ground_truth._CACHE.clear()
    ground_truth.compute_ground_truth(scene, disk_cache=False)
    truth_s = time.perf_counter() - t0
    ground_truth.compute_ground_truth(scene)  # from memory: only writes the disk cache
    return {"truth_s": round(truth_s, 2)}


def measure(scene_ref: str, bound: bool) -> dict:
    """One scene's oracle, in this process, its ground truth read from the disk cache (as `scene info`
    and a mission's scoring meet it): the figures as a dict."""
    from explorer.oracle import OracleParams, coverage_target
    from explorer.oracle.oracle import _compute
    from explorer.scene import load_scene
    from explorer.sim.ground_truth import compute_ground_truth

    scene = load_scene(scene_ref)
    truth = compute_ground_truth(scene)
    params = OracleParams()
    t0, c0 = time.perf_counter(), time.process_time()
    tour = _compute(scene, truth, params)
    oracle_s, oracle_cpu_s = time.perf_counter() - t0, time.process_time() - c0
    out: dict = {"scene": scene.name, "oracle_s": round(oracle_s, 2),
                 "oracle_cpu_s": round(oracle_cpu_s, 2),
                 "feasible_m3": round(truth.feasible_free_volume_m3, 1),
                 "target_voxels": int(coverage_target(truth).sum()),
                 "feasible_centres": int(truth.feasible_centres.sum())}
    if tour is not None:
        out.update(tour_m=round(tour.tour_m, 1), time_s=round(tour.time_s, 1), viewpoints=tour.n_viewpoints,
                   coverage=round(tour.coverage, 4), home_coverage=round(tour.home_coverage, 4),
                   candidates=tour.candidates, greedy_viewpoints=tour.greedy_viewpoints)
    if bound and tour is not None:
        out.update(_bound(scene, truth, params))
    out["peak_rss_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 0)  # LP included
    return out


def _bound(scene, truth, params) -> dict:
    from explorer.oracle import coverage_target
    from explorer.oracle.cover import cover_lower_bound, goal_count, greedy_cover
    from explorer.oracle.viewpoints import candidate_voxels, nearest_feasible_centre, voxel_centres
    from explorer.oracle.visibility import Visibility, visibility_sets

    target = coverage_target(truth)
    voxels = [nearest_feasible_centre(truth, scene.start), *candidate_voxels(truth, params.viewpoint_spacing_m)]
    points = voxel_centres(truth, voxels)
    points[0] = scene.start
    sets = visibility_sets(Visibility(scene, target, truth.origin, truth.resolution_m), points)
    goal = goal_count(sets, params.coverage_goal)
    t0 = time.perf_counter()
    lp = cover_lower_bound(sets, goal, already=(0,))
    return {"greedy_cover": len(greedy_cover(sets, goal, already=(0,))),
            "lp_bound": None if lp is None else round(lp, 2), "lp_s": round(time.perf_counter() - t0, 1)}


def scene_refs(scenes: str, generated: str, folder: Path) -> list[str]:
    """Bundled names, then generated mines written into `folder` (spec: size:a-b,size:c)."""
    from explorer.scene.generator import generate_scene, write_scene

    refs = [s for s in scenes.split(",") if s]
    for spec in (g for g in generated.split(",") if g):
        size, seeds = spec.split(":")
        lo, _, hi = seeds.partition("-")
        for seed in range(int(lo), int(hi or lo) + 1):
            path = folder / f"{size}-{seed}"
            if not path.exists():
                write_scene(generate_scene(seed, size), path)
            refs.append(str(path))
    return refs


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenes", default="corridor,tjunction,mine,mine-loops")
    parser.add_argument("--generated", default="small:1-6", help="e.g. small:1-6,medium:1-6,large:1")
    parser.add_argument("--bound", action="store_true", help="also the greedy cover's LP lower bound")
    parser.add_argument("--out", default=None, help="write the rows as JSON here")
    parser.add_argument("--one", default=None, help=argparse.SUPPRESS)  # a child process: one scene
    parser.add_argument("--truth", action="store_true", help=argparse.SUPPRESS)  # ... its ground truth only
    args = parser.parse_args()
    if args.one:
        print(json.dumps(measure_truth(args.one) if args.truth else measure(args.one, args.bound)))
        return
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "EXPLORER_CACHE_DIR": str(Path(tmp) / "cache")}  # a fresh cache, removed after
        for ref in scene_refs(args.scenes, args.generated, Path(tmp)):
            row: dict = {}
            for extra in (["--truth"], ["--bound"] if args.bound else []):
                done = subprocess.run([sys.executable, __file__, "--one", ref, *extra], capture_output=True,
                                      text=True, check=False, env=env)
                if done.returncode != 0:
                    print(f"{ref}: failed\n{done.stderr[-2000:]}", file=sys.stderr)
                    break
                row.update(json.loads(done.stdout.strip().splitlines()[-1]))
            else:
                rows.append(row)
                print(json.dumps(row), flush=True)
    if args.out:
        Path(args.out).write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
