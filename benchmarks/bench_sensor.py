"""Time scans of the default ToF sensor (360 x 90 at 1 degree, about 32,000 rays) inside a mine tunnel.

Prints, side by side: the raw ray cast, open3d's `cast_rays` and Embree's coherent packets
(`explorer/sim/embree_cast.py`, what the sensor uses when embreex's library loads; CPU ms shows the
cores each takes), a full scan in clear air (noise, endpoints), a
full scan with the scene's own hazards, and a worst case with fog, dust and gas right next to the
sensor (slab tests, range budget, backscatter, drops, observations): median and p90 milliseconds per
scan, and rays per second. The scans cycle over the tunnel network's nodes (junctions, dead ends, the
chamber, the hazard branches), so they see the mix of short and long rays a mission sees.

    .venv/bin/python benchmarks/bench_sensor.py [--scans 200] [--scene mine] [--compare REV]

With `--compare REV` the `explorer/sim/sensor.py` of git revision REV is loaded into a temporary module
and timed interleaved with the current one, scan by scan on the same positions (machine load hits both
alike), with the scene's hazards and with fog+dust+gas next to the sensor; every pair of scans is also
checked bit for bit (the compiled post-processing must not change a scan).

Uses the bundled `mine` scene when the scene loader can load it, else a rough 60 m tunnel mesh.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import subprocess
import sys
import time
import types
from collections.abc import Callable
from pathlib import Path

import numpy as np
import trimesh

from explorer.scene.model import Box, Hazard, Scene
from explorer.sim import ToFSensor, embree_cast


def rough_tunnel(length_m: float = 60.0, seed: int = 0) -> Scene:
    """A closed 3 m x 2.6 m tunnel along x with 5 cm wall roughness (about 100k triangles)."""
    mesh = trimesh.creation.box(extents=[length_m, 3.0, 2.6])
    mesh.apply_translation([length_m / 2, 0.0, 1.3])
    mesh = mesh.subdivide_to_size(0.25)
    rng = np.random.default_rng(seed)
    vertices = mesh.vertices + rng.normal(0.0, 0.05, mesh.vertices.shape)
    return Scene(
        name="rough-tunnel", description="benchmark tunnel", vertices=vertices, faces=np.asarray(mesh.faces),
        start=np.array([2.0, 0.0, 1.3]), bounds_min=np.array([0.0, -1.5, 0.0]),
        bounds_max=np.array([length_m, 1.5, 2.6]),
    )


def load_bench_scene(name: str) -> Scene:
    try:
        from explorer.scene import load_scene

        return load_scene(name)
    except Exception as exc:  # the loader or the scene may not be there yet
        print(f"(scene {name!r} not loadable: {type(exc).__name__}: {exc}; using a rough tunnel)")
        return rough_tunnel()


def with_nearby_hazards(scene: Scene, origin: np.ndarray) -> Scene:
    """The scene plus a fog box and a gas box next to `origin`, so every scan pays for degradation."""
    fog = Hazard("bench-fog", Box(origin + [2.0, -3.0, -3.0], origin + [8.0, 3.0, 3.0]), vision="fog")
    gas = Hazard("bench-gas", Box(origin + [-4.0, -3.0, -3.0], origin + [-2.0, 3.0, 3.0]), gas="flammable")
    dust = Hazard("bench-dust", Box(origin + [-3.0, 1.0, -3.0], origin + [3.0, 6.0, 3.0]), vision="dust")
    return dataclasses.replace(scene, hazards=scene.hazards + (fog, gas, dust))


def scan_points(scene: Scene) -> np.ndarray:
    """(k, 3) sensor positions: the start and the network's nodes inside the bounds."""
    candidates = [np.asarray(scene.start, dtype=np.float64)]
    if scene.network is not None:
        candidates += [np.asarray(p, dtype=np.float64) for p in scene.network.nodes.values()]
    points = np.array(candidates)
    inside = np.all((points > scene.bounds_min + 0.5) & (points < scene.bounds_max - 0.5), axis=1)
    return points[inside]


def time_ms(fn: Callable[[np.ndarray], object], points: np.ndarray, n: int) -> tuple[np.ndarray, float]:
    """Wall-clock milliseconds of each of `n` calls of `fn(point)`, cycling over `points` (after a
    warm-up), and the mean process CPU milliseconds per call (all threads: on a shared machine the
    wall clock also counts time spent waiting for a core)."""
    for p in points[:5]:
        fn(p)
    out = np.empty(n)
    cpu_started = time.process_time()
    for i in range(n):
        p = points[i % len(points)]
        started = time.perf_counter()
        fn(p)
        out[i] = (time.perf_counter() - started) * 1e3
    return out, (time.process_time() - cpu_started) * 1e3 / n


def sensor_class_at(rev: str) -> type:
    """`ToFSensor` as of git revision `rev` (its module loaded under a temporary name)."""
    repo = Path(__file__).resolve().parents[1]
    src = subprocess.run(["git", "show", f"{rev}:explorer/sim/sensor.py"], cwd=repo, capture_output=True,
                         text=True, check=True).stdout
    mod = types.ModuleType("sensor_before")
    sys.modules[mod.__name__] = mod
    exec(compile(src, "sensor_before.py", "exec"), mod.__dict__)
    return mod.ToFSensor


def compare(scene: Scene, rev: str, n: int) -> None:
    """Median ms per scan of REV's sensor and the current one, interleaved, and whether every scan matched."""
    before_cls = sensor_class_at(rev)
    origin = np.asarray(scene.start, dtype=np.float64)
    for label, sc, points in (("scene's hazards", scene, scan_points(scene)),
                              ("fog+dust+gas at 2 m", with_nearby_hazards(scene, origin), origin[None, :])):
        pair = (before_cls(sc, seed=1), ToFSensor(sc, seed=1))
        times: tuple[list[float], list[float]] = ([], [])
        same = True
        for i in range(n + 5):
            p = points[i % len(points)]
            scans = []
            for k in (0, 1) if i % 2 == 0 else (1, 0):  # alternate who goes first
                started = time.perf_counter()
                scans.append((k, pair[k].scan(p)))
                if i >= 5:
                    times[k].append((time.perf_counter() - started) * 1e3)
            a, b = (s for _, s in sorted(scans, key=lambda ks: ks[0]))
            same &= a.endpoints.tobytes() == b.endpoints.tobytes() and a.hit.tobytes() == b.hit.tobytes()
        old, new = float(np.median(times[0])), float(np.median(times[1]))
        print(f"scan, {label:22s} before {old:6.2f} ms  now {new:6.2f} ms  ratio {old / new:5.2f}"
              f"  identical scans: {same}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scans", type=int, default=200)
    parser.add_argument("--scene", default="mine")
    parser.add_argument("--compare", metavar="REV", help="time against explorer/sim/sensor.py of this git rev")
    args = parser.parse_args()
    if args.compare:
        compare(load_bench_scene(args.scene), args.compare, args.scans)
        return

    scene = load_bench_scene(args.scene)
    origin = np.asarray(scene.start, dtype=np.float64)
    points = scan_points(scene)
    clear_scene = dataclasses.replace(scene, hazards=())
    clear = ToFSensor(clear_scene)
    own = ToFSensor(scene)
    nearby = ToFSensor(with_nearby_hazards(clear_scene, origin))
    n_rays = clear.n_rays
    print(f"scene {scene.name}: {len(scene.faces)} triangles, {len(scene.hazards)} hazards;"
          f" sensor {n_rays} rays, range {clear.spec.range_m} m;"
          f" {args.scans} scans over {len(points)} positions;"
          f" load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    # open3d's sensor is made last: once its thread pool exists, its workers keep the other core busy,
    # which would show in the CPU column of whatever is timed after
    rows = [
        ("Embree packets only" if embree_cast.available() else "(no Embree: open3d again)",
         time_ms(clear.distances, points, args.scans)),
        ("scan, clear air", time_ms(clear.scan, points, args.scans)),
        ("scan, the scene's hazards", time_ms(own.scan, points, args.scans)),
        ("scan, fog+dust+gas at 2 m", time_ms(nearby.scan, origin[None, :], args.scans)),
        ("open3d cast_rays only", time_ms(ToFSensor(clear_scene, ray_caster="open3d").distances, points,
                                          args.scans)),
    ]
    sample = nearby.scan(origin)
    print(f"  (worst case: vision {sample.vision}, gas {sample.gas},"
          f" {len(sample.observations)} observations, {len(sample.hit)} rays kept)")
    base = np.median(rows[-1][1][0])
    header = ("median ms", "p90 ms", "min ms", "cpu ms", "Mrays/s", "x open3d")
    print(f"{'':28s} " + " ".join(f"{h:>{max(7, len(h))}s}" for h in header))
    for label, (ms, cpu_ms) in rows:
        median = float(np.median(ms))
        print(f"{label:28s} {median:9.2f} {np.percentile(ms, 90):7.2f} {ms.min():7.2f} {cpu_ms:7.2f}"
              f" {n_rays / median / 1e3:7.2f} {median / base:7.2f}")


if __name__ == "__main__":
    main()
