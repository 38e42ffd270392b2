"""Time scans of the default ToF sensor (360 x 90 at 1 degree, about 32,000 rays) inside a mine tunnel.

Prints, side by side: the raw open3d `cast_rays` call, a full scan in clear air (noise, endpoints), and a
full scan next to obscurant and gas hazards (slab tests, backscatter, drops, observations): median and
p90 milliseconds per scan, and rays per second.

    .venv/bin/python benchmarks/bench_sensor.py [--scans 200] [--scene mine]

Uses the bundled `mine` scene when the scene loader can load it, else a rough 60 m tunnel mesh.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Callable

import numpy as np
import trimesh

from explorer.scene.model import Box, Hazard, Scene
from explorer.sim import ToFSensor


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


def time_ms(fn: Callable[[], object], n: int) -> np.ndarray:
    for _ in range(5):
        fn()
    out = np.empty(n)
    for i in range(n):
        started = time.perf_counter()
        fn()
        out[i] = (time.perf_counter() - started) * 1e3
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scans", type=int, default=200)
    parser.add_argument("--scene", default="mine")
    args = parser.parse_args()

    scene = load_bench_scene(args.scene)
    origin = np.asarray(scene.start, dtype=np.float64)
    clear_scene = dataclasses.replace(scene, hazards=())
    clear = ToFSensor(clear_scene)
    hazardous = ToFSensor(with_nearby_hazards(clear_scene, origin))
    n_rays = clear.n_rays
    print(f"scene {scene.name}: {len(scene.faces)} triangles; sensor {n_rays} rays,"
          f" range {clear.spec.range_m} m; {args.scans} scans from {origin.round(2).tolist()}")
    rows = [
        ("open3d cast_rays only", time_ms(lambda: clear.distances(origin), args.scans)),
        ("scan, clear air", time_ms(lambda: clear.scan(origin), args.scans)),
        ("scan, fog+dust+gas nearby", time_ms(lambda: hazardous.scan(origin), args.scans)),
    ]
    sample = hazardous.scan(origin)
    print(f"  (hazard scan: vision {sample.vision}, gas {sample.gas},"
          f" {len(sample.observations)} observations, {len(sample.hit)} rays kept)")
    base = np.median(rows[0][1])
    print(f"{'':28s} {'median ms':>10s} {'p90 ms':>8s} {'Mrays/s':>8s} {'x cast':>7s}")
    for label, ms in rows:
        median = float(np.median(ms))
        print(f"{label:28s} {median:10.2f} {np.percentile(ms, 90):8.2f} {n_rays / median / 1e3:8.2f}"
              f" {median / base:7.2f}")


if __name__ == "__main__":
    main()
