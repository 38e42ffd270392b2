"""Scene meshing and ground-truth timings: medians over a few runs, uncached.

Run: .venv/bin/python benchmarks/bench_scenes.py [--repeats 3] [--large]
"""

from __future__ import annotations

import argparse
import statistics
import time

from explorer.scene import load_scene
from explorer.scene.generator import generate_scene
from explorer.scene.loader import scene_from_dict
from explorer.scene.network import mesh_network
from explorer.sim import ground_truth


def median_s(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--large", action="store_true", help="also ground truth of a generated large mine")
    args = parser.parse_args()
    print(f"{'scene':<16}{'triangles':>10}{'mesh s':>9}{'truth s':>9}{'reachable m3':>14}{'feasible m3':>13}")
    names = ["corridor", "tjunction", "mine-loops", "mine"]
    for name in names:
        scene = load_scene(name)
        bounds = (scene.bounds_min, scene.bounds_max)
        mesh_s = median_s(lambda s=scene, b=bounds: mesh_network(s.network, b), args.repeats)

        def truth(s=scene):
            ground_truth._CACHE.clear()
            return ground_truth.compute_ground_truth(s)

        truth_s = median_s(truth, args.repeats)
        gt = truth()
        print(f"{name:<16}{len(scene.faces):>10}{mesh_s:>9.2f}{truth_s:>9.2f}"
              f"{gt.reachable_free_volume_m3:>14.0f}{gt.feasible_free_volume_m3:>13.0f}")
    for size in ("small", "medium", "large"):
        data = generate_scene(1, size)
        t0 = time.perf_counter()
        scene = scene_from_dict(data)
        mesh_s = time.perf_counter() - t0
        truth_s, reach, feas = float("nan"), float("nan"), float("nan")
        if size != "large" or args.large:
            t0 = time.perf_counter()
            gt = ground_truth.compute_ground_truth(scene)
            truth_s, reach, feas = time.perf_counter() - t0, gt.reachable_free_volume_m3, gt.feasible_free_volume_m3
        print(f"{'gen-' + size:<16}{len(scene.faces):>10}{mesh_s:>9.2f}{truth_s:>9.2f}{reach:>14.0f}{feas:>13.0f}")


if __name__ == "__main__":
    main()
