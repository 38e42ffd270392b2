"""A server killed mid-mission leaves a record that agrees with its event log once it starts again: the
half-written last line is dropped and event_count is what the log holds."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from console_fixtures import free_port, make_client  # noqa: F401 (fixtures)

from server.records import MissionRecord, Records, recover_event_log
from server.settings import Settings


def _log(path: Path, events: int, torn: bool) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [json.dumps({"kind": "move", "time_s": float(i), "seq": i}) for i in range(events)]
    text = "\n".join(lines) + "\n"
    if torn:
        text += '{"kind": "scan", "time_s": 286.0, "ori'
    path.write_text(text)


def test_recovery_counts_the_events_and_drops_a_torn_line(tmp_path):
    path = tmp_path / "events.jsonl"
    _log(path, 286, torn=True)
    assert recover_event_log(path) == 286
    assert path.read_text().endswith("}\n") and len(path.read_text().splitlines()) == 286
    assert recover_event_log(path) == 286  # idempotent
    assert recover_event_log(tmp_path / "missing.jsonl") == 0
    (tmp_path / "torn-only.jsonl").write_text('{"kind": "sc')
    assert recover_event_log(tmp_path / "torn-only.jsonl") == 0


def test_an_interrupted_record_agrees_with_its_event_log(make_client, tmp_path):  # noqa: F811
    data = tmp_path / "killed"
    settings = Settings(data_dir=data)
    log = settings.missions_dir / "m-killed" / "events.jsonl"
    _log(log, 286, torn=True)
    records = Records(settings.records_path)
    records.create(MissionRecord(id="m-killed", scene="tjunction", strategy="semantic", preset=None, budget_s=None,
                                 speed=1.0, seed=0, state="running", event_log=str(log)))
    c = make_client(data_dir=data)
    body = c.get("/api/missions/m-killed").json()
    assert body["state"] == "interrupted" and body["event_count"] == 286
    stream = c.get("/api/missions/m-killed/events").text
    assert stream.count("event: move") == 286 and stream.rstrip().endswith("data: {}")


@pytest.mark.slow
def test_kill_9_mid_mission_then_restart(tmp_path):
    port, viser_port = free_port(), free_port()
    data = tmp_path / "data"
    cmd = [sys.executable, "-m", "explorer.cli", "serve", "--port", str(port), "--viser-port", str(viser_port),
           "--scene", "corridor", "--data-dir", str(data)]
    env = {k: v for k, v in os.environ.items() if k != "EXPLORER_TOKEN"}
    server = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                httpx.get(f"{base}/api/health", timeout=2)
                break
            except httpx.HTTPError:
                assert time.monotonic() < deadline and server.poll() is None, "explorer serve did not start"
                time.sleep(0.3)
        mission_id = httpx.post(f"{base}/api/missions", json={"scene": "corridor", "speed": 1}, timeout=30).json()["id"]
        log = data / "missions" / mission_id / "events.jsonl"
        deadline = time.monotonic() + 180
        while not (log.is_file() and log.stat().st_size > 20_000):  # flying, some events written
            assert time.monotonic() < deadline, "the mission wrote no events"
            time.sleep(0.2)
    finally:
        server.send_signal(signal.SIGKILL)
        server.wait(30)
    records = Records(Settings(data_dir=data).records_path)
    record = records.get(mission_id)
    assert record is not None and record.state == "interrupted"
    lines = [line for line in log.read_text().splitlines() if line.strip()]
    assert all(json.loads(line) for line in lines)
    assert record.event_count == len(lines) > 0
