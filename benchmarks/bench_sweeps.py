"""Sweep throughput: missions per hour on Ray and on the plain process pool, with 1 and 2 local workers,
measured side by side in one run.

Each round runs the same sweep (`explorer bench ... --no-report`, a fresh store each time) once per
configuration, the order rotated from round to round so that a drift of the machine's load falls on
every configuration alike; a warm-up round fills the ground-truth and oracle caches and is not counted.
Also timed each round: a bare local Ray start (ray.init, one empty task, shutdown), Ray's fixed cost per
sweep. Printed: per configuration the median wall time and missions per hour, and the per-round
ratios (medians): Ray over pool at 1 and at 2 workers, and 1 over 2 workers for each backend.

Ray's overhead per mission = (Ray's sweep wall - the pool's sweep wall) / missions, as a share of the
pool's wall per mission; also given without Ray's fixed start (the bare start of the same round).

Usage: .venv/bin/python benchmarks/bench_sweeps.py [--rounds 5] [--scenes tjunction,corridor]
       [--strategies frontier,nearest] [--seeds 0-1] [--configs ray-1,pool-1,ray-2,pool-2] [--json results.json]

`--configs` picks some of the four (the ratios of the ones left out are not printed): scaling from 1 to
2 workers alone, over a sweep long enough that Ray's start and the last mission's tail are small parts
of it, is `--configs ray-1,ray-2`.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXPLORER = str(Path(sys.executable).with_name("explorer"))
RAY_START = ("import ray, logging; ray.init(address='local', num_cpus={n}, include_dashboard=False, "
             "logging_level=logging.WARNING, log_to_driver=False); ray.get(ray.remote(lambda: 0).remote()); "
             "ray.shutdown()")
CONFIGS = (("ray", 1), ("pool", 1), ("ray", 2), ("pool", 2))


def run_sweep(backend: str, workers: int, sweep: list[str]) -> tuple[float, int]:
    """Wall seconds of one whole sweep (the CLI process from start to exit) and missions flown."""
    with tempfile.TemporaryDirectory(prefix="bench-sweeps-") as out:
        cmd = [EXPLORER, "bench", *sweep, "--backend", backend, "--jobs", str(workers), "--out", out,
               "--json-progress", "--no-report"]
        t0 = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - t0
        if done.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed: {done.stderr.strip().splitlines()[-1:]}")
        last = json.loads(done.stdout.strip().splitlines()[-1])
        return wall, int(last["done"])


def ray_start(workers: int) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", RAY_START.format(n=workers)], check=True, capture_output=True)
    return time.perf_counter() - t0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--scenes", default="tjunction,corridor")
    parser.add_argument("--strategies", default="frontier,nearest")
    parser.add_argument("--seeds", default="0-1")
    parser.add_argument("--configs", default=",".join(f"{b}-{w}" for b, w in CONFIGS))
    parser.add_argument("--json", dest="json_path", default=None)
    args = parser.parse_args()
    wanted = args.configs.split(",")
    configs = tuple(c for c in CONFIGS if f"{c[0]}-{c[1]}" in wanted)
    if len(configs) != len(wanted):
        raise SystemExit(f"--configs: expected some of {', '.join(f'{b}-{w}' for b, w in CONFIGS)}, got {args.configs}")
    sweep = ["--scenes", args.scenes, "--strategies", args.strategies, "--seeds", args.seeds]
    for backend, workers in configs[:1]:  # warm-up: caches filled, not counted
        run_sweep(backend, workers, sweep)
    walls: dict[str, list[float]] = {f"{b}-{w}": [] for b, w in configs}
    starts: dict[int, list[float]] = {1: [], 2: []}
    missions = 0
    for r in range(args.rounds):
        order = configs[r % len(configs):] + configs[:r % len(configs)]
        for backend, workers in order:
            wall, missions = run_sweep(backend, workers, sweep)
            walls[f"{backend}-{workers}"].append(wall)
            print(f"round {r + 1}: {backend} x{workers}: {wall:.1f} s", file=sys.stderr, flush=True)
        for workers in (1, 2):
            starts[workers].append(ray_start(workers))
    med = {k: statistics.median(v) for k, v in walls.items()}
    pairs = {"ray/pool x1": ("ray-1", "pool-1"), "ray/pool x2": ("ray-2", "pool-2"), "ray x1/x2": ("ray-1", "ray-2"),
             "pool x1/x2": ("pool-1", "pool-2")}
    ratio = {name: [x / y for x, y in zip(walls[a], walls[b], strict=True)]
             for name, (a, b) in pairs.items() if a in walls and b in walls}
    if "ray-1" in walls and "ray-2" in walls:  # throughput once Ray has started (a long sweep's)
        ratio["ray x1/x2 without Ray's start"] = [(x - s1) / (y - s2) for x, y, s1, s2 in zip(
            walls["ray-1"], walls["ray-2"], starts[1], starts[2], strict=True)]
    overhead = {}
    for w in (w for w in (1, 2) if f"ray-{w}" in walls and f"pool-{w}" in walls):
        per = [(r - p) / p for r, p in zip(walls[f"ray-{w}"], walls[f"pool-{w}"], strict=True)]
        bare = [(r - s - p) / p for r, s, p in zip(walls[f"ray-{w}"], starts[w], walls[f"pool-{w}"], strict=True)]
        overhead[f"x{w}"] = {"per_mission_s": statistics.median(
            (r - p) / missions for r, p in zip(walls[f"ray-{w}"], walls[f"pool-{w}"], strict=True)),
            "share": statistics.median(per), "share_without_ray_start": statistics.median(bare),
            "ray_start_s": statistics.median(starts[w])}
    print(f"{missions} missions a sweep ({' '.join(sweep)}), {args.rounds} rounds, medians")
    print("| configuration | wall s (min-max) | missions per hour |")
    print("|---|---|---|")
    for key, values in walls.items():
        print(f"| {key} | {med[key]:.1f} ({min(values):.1f}-{max(values):.1f}) | {3600 * missions / med[key]:.0f} |")
    print("| ratio (per round) | median | min-max |")
    print("|---|---|---|")
    for key, values in ratio.items():
        print(f"| {key} | {statistics.median(values):.3f} | {min(values):.3f}-{max(values):.3f} |")
    for key, o in overhead.items():
        print(f"Ray overhead {key}: {o['per_mission_s']:+.2f} s per mission, {100 * o['share']:+.1f} % of the pool's "
              f"wall ({100 * o['share_without_ray_start']:+.1f} % without Ray's start of {o['ray_start_s']:.1f} s)")
    if args.json_path:
        Path(args.json_path).write_text(json.dumps({"walls": walls, "ray_start_s": starts, "ratios": ratio,
                                                    "overhead": overhead, "missions": missions}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
