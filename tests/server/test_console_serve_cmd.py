"""Smoke test of `explorer serve`: it starts both servers on the given ports, prints the console URL,
answers the API and serves the page; bad arguments are one clear line and exit code 2."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import pytest
from console_fixtures import free_port  # noqa: E402

pytestmark = pytest.mark.slow


def _explorer(*args: str, stderr: int = subprocess.PIPE) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env.pop("EXPLORER_TOKEN", None)
    return subprocess.Popen([sys.executable, "-m", "explorer.cli", *args], stdout=subprocess.PIPE,
                            stderr=stderr, text=True, env=env)


def _lines_until(proc: subprocess.Popen, prefix: str) -> list[str]:
    """stdout lines up to and including the first that starts with `prefix` (viser's banner comes first)."""
    lines: list[str] = []
    for line in proc.stdout:
        lines.append(line)
        if line.startswith(prefix):
            return lines
    raise AssertionError(f"no line starting with {prefix!r} in {lines}")


def test_serve_starts_the_console(tmp_path: Path):
    port, viser_port = free_port(), free_port()
    proc = _explorer("serve", "--port", str(port), "--viser-port", str(viser_port), "--scene", "tjunction",
                     "--data-dir", str(tmp_path / "data"), stderr=subprocess.DEVNULL)
    try:
        url_line = _lines_until(proc, "Mine Explorer console:")[-1]
        assert f"http://127.0.0.1:{port}/" in url_line
        deadline = time.monotonic() + 60
        while True:
            try:
                health = httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=2).json()
                break
            except httpx.TransportError:
                assert time.monotonic() < deadline, "the API never answered"
                time.sleep(0.2)
        assert health["default_scene"] == "tjunction" and health["viser_url"] == f":{viser_port}"
        assert health["token_required"] is False
        page = httpx.get(f"http://127.0.0.1:{port}/", timeout=5)
        assert page.status_code == 200 and "Mine Explorer" in page.text
        assert httpx.get(f"http://127.0.0.1:{viser_port}/", timeout=5).status_code == 200
        assert (tmp_path / "data" / "records.sqlite").is_file()
    finally:
        proc.terminate()
        proc.wait(20)


def _wait_for_api(port: int) -> None:
    deadline = time.monotonic() + 60
    while True:
        try:
            httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=2)
            return
        except httpx.TransportError:
            assert time.monotonic() < deadline, "the API never answered"
            time.sleep(0.2)


def test_ctrl_c_stops_the_server_while_a_page_follows_a_mission(tmp_path: Path):
    """A live event stream used to keep uvicorn waiting for as long as the mission flew (SIGTERM and
    Ctrl+C did nothing for minutes): the stream ends when the server stops, the mission is aborted and
    recorded, and the process exits."""
    port, viser_port = free_port(), free_port()
    data = tmp_path / "data"
    proc = _explorer("serve", "--port", str(port), "--viser-port", str(viser_port), "--scene", "tjunction",
                     "--data-dir", str(data), stderr=subprocess.PIPE)
    try:
        _lines_until(proc, "Mine Explorer console:")
        _wait_for_api(port)
        base = f"http://127.0.0.1:{port}/api/missions"
        started = httpx.post(base, json={"scene": "tjunction", "speed": 1}, timeout=10).json()
        lines: list[str] = []

        def follow() -> None:  # as the page's EventSource does: read everything as it comes
            with contextlib.suppress(httpx.HTTPError), httpx.stream(
                    "GET", f"{base}/{started['id']}/events", timeout=30) as stream:
                lines.extend(stream.iter_lines())

        reader = threading.Thread(target=follow, daemon=True)
        reader.start()
        deadline = time.monotonic() + 20
        while not any(line.startswith("event: move") for line in lines):
            assert time.monotonic() < deadline, "the mission never moved"
            time.sleep(0.1)
        proc.send_signal(signal.SIGTERM)
        proc.wait(15)
        assert proc.returncode in (0, -signal.SIGTERM)  # uvicorn re-raises the signal once it has stopped
        err = proc.stderr.read()
        assert "Traceback" not in err and "ERROR" not in err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    restarted = _explorer("serve", "--port", str(port), "--viser-port", str(viser_port), "--scene",
                          "tjunction", "--data-dir", str(data), stderr=subprocess.DEVNULL)
    try:
        _lines_until(restarted, "Mine Explorer console:")
        _wait_for_api(port)
        record = httpx.get(f"http://127.0.0.1:{port}/api/missions/{started['id']}", timeout=5).json()
        assert record["state"] in ("aborted", "interrupted")  # kept, with what it had flown
    finally:
        restarted.terminate()
        restarted.wait(20)


def test_serve_off_loopback_prints_a_token(tmp_path: Path):
    port, viser_port = free_port(), free_port()
    proc = _explorer("serve", "--host", "0.0.0.0", "--port", str(port), "--viser-port", str(viser_port),
                     "--scene", "tjunction", "--data-dir", str(tmp_path / "data"), stderr=subprocess.DEVNULL)
    try:
        assert "http://127.0.0.1:" in _lines_until(proc, "Mine Explorer console:")[-1]
        token_line = proc.stdout.readline()
        assert token_line.startswith("API token") and len(token_line.split(": ", 1)[1].strip()) >= 20
    finally:
        proc.terminate()
        proc.wait(20)


def test_serve_refuses_bad_arguments_in_one_line(tmp_path: Path):
    proc = _explorer("serve", "--scene", "atlantis", "--port", str(free_port()), "--viser-port",
                     str(free_port()), "--data-dir", str(tmp_path / "d"))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert "atlantis" in err and "Traceback" not in err
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        taken = busy.getsockname()[1]
        proc = _explorer("serve", "--port", str(taken), "--viser-port", str(free_port()),
                         "--data-dir", str(tmp_path / "d"))
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert f"--port {taken}" in err and "Traceback" not in err
