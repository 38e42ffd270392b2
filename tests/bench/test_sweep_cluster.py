"""The cluster recipe of docs/sweeps.md on one machine: a head node and a worker node started with
`ray start` on ports of their own, a sweep sent to them with `--address`, every mission stored and
both nodes flying; the nodes are stopped afterwards (`ray start --block` ends its node on SIGTERM)."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from explorer.bench.store import ResultsStore
from explorer.cli import main

pytestmark = pytest.mark.slow
RAY = str(Path(sys.executable).with_name("ray"))
NODE_PORTS = ("--node-manager-port", "--object-manager-port", "--dashboard-agent-listen-port",
              "--dashboard-agent-grpc-port", "--runtime-env-agent-port", "--metrics-export-port")


def _free_ports(n: int) -> list[int]:
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def _node(args: list[str]) -> subprocess.Popen:
    ports = _free_ports(len(NODE_PORTS) + 1)
    low = 20000 + ports[-1] % 20000
    cmd = [RAY, "start", "--block", "--num-cpus", "1", "--disable-usage-stats", "--object-store-memory", "200000000",
           "--min-worker-port", str(low), "--max-worker-port", str(low + 60), *args]
    for flag, port in zip(NODE_PORTS, ports, strict=False):
        cmd += [flag, str(port)]
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, start_new_session=True)


def _wait_for_nodes(address: str, count: int, timeout_s: float = 120.0) -> None:
    probe = ("import ray, sys; ray.init(address=sys.argv[1], log_to_driver=False, logging_level='ERROR'); "
             "print(sum(n['Alive'] for n in ray.nodes()))")
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        out = subprocess.run([sys.executable, "-c", probe, address], capture_output=True, text=True, check=False)
        if out.returncode == 0 and out.stdout.strip().splitlines()[-1:] == [str(count)]:
            return
    raise AssertionError(f"the cluster at {address} did not show {count} nodes in {timeout_s:.0f} s")


def test_a_sweep_on_a_two_node_cluster(tmp_path: Path, capsys) -> None:
    (head_port,) = _free_ports(1)
    address = f"127.0.0.1:{head_port}"
    nodes = [_node(["--head", "--port", str(head_port), "--include-dashboard", "false"])]
    try:
        _wait_for_nodes(address, 1)
        nodes.append(_node(["--address", address]))
        _wait_for_nodes(address, 2)
        out = tmp_path / "store"
        sweep = ["--scenes", "corridor,tjunction", "--strategies", "frontier,nearest", "--seeds", "0-0"]
        assert main(["bench", *sweep, "--address", address, "--out", str(out), "--json-progress", "--no-report"]) == 0
        last = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        assert last["done"] == 4 and last["failed"] == 0
        rows = ResultsStore(out).rows()
        assert all(r["status"] == "ok" and r["backend"] == "ray" for r in rows)
        assert len({r["worker"] for r in rows}) == 2  # one CPU a node: the second task ran on the other node
    finally:
        for node in reversed(nodes):
            node.send_signal(signal.SIGTERM)
        for node in nodes:
            try:
                node.wait(timeout=60)
            except subprocess.TimeoutExpired:
                os.killpg(node.pid, signal.SIGKILL)
                node.wait(timeout=10)
