"""Console benchmark: what the console costs a mission, and how fast the API answers while one flies.

1. Mission overhead: the same deterministic mission (fixed think time, same seed) run side by side
   (a) bare `Mission.run()`, (b) through the `MissionRunner` (records, event log, live snapshots),
   (c) through the runner with the viser `Scene3D` sink. Prints wall and CPU medians, the ratios to
   (a), the 3D flush rate (flushes per wall second), and the share of each run's wall time spent in
   the console's own per-event work (measured inside the same run, so machine load cancels out; on a
   shared machine the run-to-run noise is larger than the overhead being measured).
2. API latency: `/api/health`, `/api/missions/{id}` and `/graph` answered by a real uvicorn server,
   idle and while a mission runs at full speed. Prints median / p95 / max in ms.

Usage: .venv/bin/python benchmarks/bench_console.py [--scene tjunction] [--repeats 2]
"""

from __future__ import annotations

import argparse
import socket
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx
import uvicorn
import viser

from explorer.mission import Mission, MissionConfig
from explorer.scene import load_scene
from server.app import create_app
from server.records import Records
from server.runner import MissionRequest, MissionRunner
from server.scene3d import Scene3D
from server.settings import Settings


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


SHARES: dict[str, list[float]] = {}


def bare(scene, config) -> tuple[float, float]:
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in Mission(scene, config).run():
        pass
    return time.perf_counter() - t0, time.process_time() - c0


def through_runner(scene, config, with_3d: bool, tmp: Path) -> tuple[float, float, float]:
    sinks, server, view = [], None, None
    if with_3d:
        server = viser.ViserServer(host="127.0.0.1", port=_port(), verbose=False)
        view = Scene3D(server)
        sinks = [view]
    runner = MissionRunner(Records(tmp / "r.sqlite"), tmp / "missions", sinks=sinks)
    handle, spent = runner._handle, [0.0]

    def timed_handle(*args):  # the console's own work per event, 3D sink included
        t = time.perf_counter()
        line = handle(*args)
        spent[0] += time.perf_counter() - t
        return line

    runner._handle = timed_handle  # type: ignore[method-assign]
    t0, c0 = time.perf_counter(), time.process_time()
    runner.start(MissionRequest(f"b{time.time_ns()}", scene.name, scene, config, None, None))
    runner.wait()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rate = view.flushes / wall if view is not None else 0.0
    if server is not None:
        server.stop()
    SHARES.setdefault("runner+3d" if with_3d else "runner", []).append(spent[0] / wall)
    return wall, cpu, rate


def overhead(scene, repeats: int) -> None:
    config = MissionConfig(strategy="semantic", seed=0, think_time_s=0.05)
    walls: dict[str, list[float]] = {"bare": [], "runner": [], "runner+3d": []}
    cpus: dict[str, list[float]] = {"bare": [], "runner": [], "runner+3d": []}
    rates = []
    bare(scene, config)  # warm-up: numba compilation and mesh caches are not the console's cost
    with tempfile.TemporaryDirectory() as d:
        for i in range(repeats):  # interleaved so that machine load hits all three alike
            for name in walls:
                if name == "bare":
                    wall, cpu = bare(scene, config)
                else:
                    wall, cpu, rate = through_runner(scene, config, name == "runner+3d", Path(d) / f"{name}{i}")
                    if name == "runner+3d":
                        rates.append(rate)
                walls[name].append(wall)
                cpus[name].append(cpu)
    print(f"mission overhead on {scene.name} ({repeats} runs each, interleaved). CPU seconds (all threads of"
          " this process) are less disturbed by other load on the machine than wall seconds.")
    base_wall, base_cpu = statistics.median(walls["bare"]), statistics.median(cpus["bare"])
    for name in walls:
        wall, cpu = statistics.median(walls[name]), statistics.median(cpus[name])
        print(f"  {name:10s} median wall {wall:6.2f} s (ratio {wall / base_wall:5.3f})   "
              f"median CPU {cpu:6.2f} s (ratio {cpu / base_cpu:5.3f})")
    print(f"  3D flushes per wall second: median {statistics.median(rates):.1f}")
    for name, shares in SHARES.items():
        print(f"  share of the {name} run's wall time spent in the console's fan-out (same run, so "
              f"robust to load): median {100 * statistics.median(shares):.1f} %")


def _lat(client: httpx.Client, path: str) -> float:
    t0 = time.perf_counter()
    client.get(path).raise_for_status()
    return (time.perf_counter() - t0) * 1000


def _summary(label: str, values: list[float]) -> None:
    values = sorted(values)
    print(f"  {label:28s} n={len(values):4d} median {statistics.median(values):6.1f} ms   "
          f"p95 {values[int(0.95 * (len(values) - 1))]:6.1f} ms   max {values[-1]:6.1f} ms")


def latency(scene_name: str) -> None:
    sys.setswitchinterval(0.001)  # as `explorer serve` does
    port = _port()
    with tempfile.TemporaryDirectory() as d:
        app = create_app(Settings(port=port, viser_port=_port(), data_dir=Path(d), default_scene=scene_name))
        server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
        thread = threading.Thread(target=server.run, daemon=True)
        thread.start()
        while not server.started:
            time.sleep(0.05)
        client = httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=10)
        first = client.post("/api/missions", json={"scene": scene_name, "speed": 0}).json()["id"]
        while client.get(f"/api/missions/{first}").json()["state"] == "running":
            time.sleep(0.2)
        idle = {"health": [], "detail": [], "graph": []}
        for _ in range(150):
            idle["health"].append(_lat(client, "/api/health"))
            idle["detail"].append(_lat(client, f"/api/missions/{first}"))
            idle["graph"].append(_lat(client, f"/api/missions/{first}/graph"))
            time.sleep(0.02)
        mission_id = client.post("/api/missions", json={"scene": scene_name, "speed": 0}).json()["id"]
        busy = {"health": [], "detail": [], "graph": []}
        while client.get("/api/health").json()["mission_running"]:
            busy["health"].append(_lat(client, "/api/health"))
            busy["detail"].append(_lat(client, f"/api/missions/{mission_id}"))
            busy["graph"].append(_lat(client, f"/api/missions/{mission_id}/graph"))
            time.sleep(0.02)
        server.should_exit = True
        thread.join(10)
    print(f"API latency on {scene_name}: idle vs a mission at full speed")
    for key in idle:
        _summary(f"{key} (idle)", idle[key])
        _summary(f"{key} (mission flying)", busy[key])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="tjunction")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--skip-overhead", action="store_true")
    parser.add_argument("--skip-latency", action="store_true")
    args = parser.parse_args()
    scene = load_scene(args.scene)
    if not args.skip_overhead:
        overhead(scene, args.repeats)
    if not args.skip_latency:
        latency(args.scene)


if __name__ == "__main__":
    main()
