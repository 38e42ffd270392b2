"""Soak: many missions in one `explorer serve`, and whether its memory stays flat.

Starts `explorer serve` on free loopback ports with a fresh data dir, flies `--missions` missions one
after another through the REST API (tiny scenes, alternating corridor and tjunction, as fast as
possible, the seed cycling), polls the mission as the console does, and reads the server's resident
memory (VmRSS of its process) after each one. Reports the RSS after the warm-up missions and at the
end, the growth between them in % and the slope of a least-squares line through the post-warm-up
readings (MB per mission), the missions' wall times, /api/health latency while missions fly, and
every answer that was not 2xx. The server is stopped at the end, whatever happens.

    python benchmarks/soak_console.py --missions 200 --out out/soak.json
    python benchmarks/soak_console.py --missions 200 --explorer /path/to/other/explorer   # side by side
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

SCENES = ("corridor", "tjunction")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no VmRSS for process {pid}")


def slope(ys: list[float]) -> float:
    """Least-squares slope of `ys` against 0, 1, 2, ... (units of y per step)."""
    n = len(ys)
    if n < 2:
        return 0.0
    mx, my = (n - 1) / 2.0, statistics.fmean(ys)
    return sum((i - mx) * (y - my) for i, y in enumerate(ys)) / sum((i - mx) ** 2 for i in range(n))


def start_server(explorer: list[str], data_dir: Path) -> tuple[subprocess.Popen, str]:
    port, viser_port = free_port(), free_port()
    env = {k: v for k, v in os.environ.items() if k != "EXPLORER_TOKEN"}
    proc = subprocess.Popen([*explorer, "serve", "--port", str(port), "--viser-port", str(viser_port),
                             "--scene", SCENES[0], "--data-dir", str(data_dir)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 300
    while True:
        try:
            httpx.get(f"{base}/api/health", timeout=2).raise_for_status()
            return proc, base
        except httpx.HTTPError:
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"explorer serve did not start: {proc.stderr.read().decode()[-2000:]}") from None
            time.sleep(0.5)


def fly(http: httpx.Client, base: str, index: int, problems: list[str], health_ms: list[float]) -> float:
    """One mission to its end; returns its wall time (s). Records non-2xx answers in `problems`."""
    body = {"scene": SCENES[index % len(SCENES)], "seed": index % 7, "speed": 0}
    t0 = time.monotonic()
    r = http.post(f"{base}/api/missions", json=body)
    if r.status_code != 201:
        problems.append(f"start {index}: {r.status_code} {r.text[:200]}")
        return time.monotonic() - t0
    mission_id = r.json()["id"]
    while True:
        t = time.monotonic()
        h = http.get(f"{base}/api/health")
        health_ms.append((time.monotonic() - t) * 1000)
        d = http.get(f"{base}/api/missions/{mission_id}")
        for answer in (h, d):
            if answer.status_code >= 300:
                problems.append(f"poll {index}: {answer.status_code} {answer.text[:200]}")
        if d.status_code == 200 and d.json()["state"] != "running":
            if d.json()["state"] != "finished":
                problems.append(f"mission {index} ended {d.json()['state']}: {d.json()['error']}")
            return time.monotonic() - t0
        if time.monotonic() - t0 > 300:
            problems.append(f"mission {index} still flying after 300 s")
            return time.monotonic() - t0
        time.sleep(0.2)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--missions", type=int, default=200)
    parser.add_argument("--warmup", type=int, default=20, help="missions before the baseline reading")
    parser.add_argument("--explorer", default=None, help="the explorer command (default: this Python's)")
    parser.add_argument("--out", type=Path, default=None, help="write the figures as JSON here")
    args = parser.parse_args()
    if not 0 < args.warmup < args.missions:
        parser.error("--warmup must be more than 0 and less than --missions")
    explorer = [args.explorer] if args.explorer else [sys.executable, "-m", "explorer.cli"]
    data_dir = Path(tempfile.mkdtemp(prefix="soak-"))
    proc, base = start_server(explorer, data_dir)
    readings, walls, problems, health_ms = [], [], [], []
    t_start = time.monotonic()
    try:
        with httpx.Client(timeout=60) as http:
            for i in range(args.missions):
                walls.append(fly(http, base, i, problems, health_ms))
                readings.append(rss_mb(proc.pid))
                if (i + 1) % 20 == 0:
                    print(f"{i + 1:4d} missions  RSS {readings[-1]:7.1f} MB  problems {len(problems)}",
                          file=sys.stderr, flush=True)
    finally:
        proc.terminate()
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
        shutil.rmtree(data_dir, ignore_errors=True)
    after_warmup = readings[args.warmup - 1]
    tail = readings[args.warmup - 1:]
    health_sorted = sorted(health_ms)
    result = {
        "missions": args.missions, "warmup": args.warmup, "wall_s": round(time.monotonic() - t_start, 1),
        "rss_first_mb": round(readings[0], 1), "rss_after_warmup_mb": round(after_warmup, 1),
        "rss_end_mb": round(readings[-1], 1), "rss_max_after_warmup_mb": round(max(tail), 1),
        "growth_after_warmup_pct": round(100.0 * (readings[-1] - after_warmup) / after_warmup, 2),
        "slope_mb_per_mission": round(slope(tail), 4),
        "mission_wall_s_median": round(statistics.median(walls), 2),
        "health_ms_median": round(statistics.median(health_ms), 1),
        "health_ms_p99": round(health_sorted[int(0.99 * (len(health_sorted) - 1))], 1),
        "problems": problems, "rss_mb": [round(r, 1) for r in readings],
    }
    text = json.dumps(result, indent=1)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
    summary = {k: v for k, v in result.items() if k != "rss_mb"}
    print(json.dumps(summary, indent=1))
    return 0 if not problems else 1


if __name__ == "__main__":
    sys.exit(main())
