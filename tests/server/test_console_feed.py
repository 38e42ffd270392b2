"""The server-wide live feed (GET /api/feed): a page opened before a mission started hears it start,
progress and end; two pages hear the same notices in the same order; a reconnecting page gets what it
missed, or a fresh hello when it cannot."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator

import httpx
import pytest
from console_fixtures import live_server, scripted

from server.app import create_app
from server.feed import Feed
from server.settings import Settings


def sse_messages(response: httpx.Response) -> Iterator[tuple[str, str, dict]]:
    """(id, event, data) of each message of a text/event-stream response."""
    fields: dict[str, str] = {}
    for line in response.iter_lines():
        if not line:
            if "data" in fields:
                yield fields.get("id", ""), fields.get("event", "message"), json.loads(fields["data"])
            fields = {}
        elif not line.startswith(":"):
            name, _, value = line.partition(":")
            fields[name] = fields.get(name, "") + value.removeprefix(" ")


def collect(url: str, until: callable, out: list, headers: dict | None = None, timeout_s: float = 60.0) -> None:
    """Read the feed at `url` into `out` until `until(out)` holds (or the time is up)."""
    deadline = time.monotonic() + timeout_s
    with httpx.stream("GET", url, headers=headers or {}, timeout=timeout_s) as response:
        assert response.status_code == 200, response.read()
        for message in sse_messages(response):
            out.append(message)
            if until(out) or time.monotonic() > deadline:
                return


def _ended(messages: list) -> bool:
    return any(kind == "mission" and data["state"] != "running" for _, kind, data in messages)


@pytest.fixture
def served(tmp_path):
    app = create_app(Settings(data_dir=tmp_path / "data", default_scene="tjunction"),
                     mission_factory=scripted(steps=30, step_time_s=0.5))
    with live_server(app) as base:
        yield base, app


def test_a_feed_opened_before_the_mission_hears_it_start_progress_and_end(served):
    base, _ = served
    pages: list[list] = [[], []]
    readers = [threading.Thread(target=collect, args=(f"{base}/api/feed", _ended, out)) for out in pages]
    for reader in readers:
        reader.start()
    deadline = time.monotonic() + 30
    while not all(page for page in pages) and time.monotonic() < deadline:  # both said hello
        time.sleep(0.02)
    assert all(page and page[0][1] == "hello" for page in pages)
    assert pages[0][0][2]["mission_running"] is False and pages[0][0][2]["mission"] is None

    created = httpx.post(f"{base}/api/missions", json={"scene": "tjunction", "strategy": "nearest", "speed": 200})
    assert created.status_code == 201, created.text
    mission_id = created.json()["id"]
    for reader in readers:
        reader.join(60)
    for page in pages:
        kinds = [kind for _, kind, _ in page]
        started = next(d for _, k, d in page if k == "mission")
        assert started["id"] == mission_id and started["state"] == "running" and started["scene"] == "tjunction"
        assert "status" in kinds and "decision" in kinds and "graph" in kinds
        status = next(d for _, k, d in page if k == "status")
        assert status["id"] == mission_id and status["status"]["time_s"] >= 0
        ended = [d for _, k, d in page if k == "mission"][-1]
        assert ended["state"] == "finished" and ended["end_reason"] == "explored"
    first, second = ([(i, k) for i, k, _ in page[1:]] for page in pages)  # after each page's hello
    common = min(len(first), len(second))
    assert first[:common] == second[:common], "two pages hear the same notices in the same order"


def test_a_reconnecting_page_gets_what_it_missed_or_a_fresh_hello(served):
    base, app = served
    created = httpx.post(f"{base}/api/missions", json={"scene": "tjunction", "speed": 0})
    assert created.status_code == 201
    feed = app.state.console.feed
    deadline = time.monotonic() + 60
    while app.state.console.runner.busy() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert feed.last_seq >= 4
    resumed: list = []
    collect(f"{base}/api/feed", lambda out: len(out) >= 2, resumed, headers={"Last-Event-ID": f"{feed.boot}:2"})
    assert resumed[0][0] == f"{feed.boot}:3" and resumed[1][0] == f"{feed.boot}:4"  # no hello: nothing lost
    fresh: list = []
    collect(f"{base}/api/feed", lambda out: len(out) >= 1, fresh, headers={"Last-Event-ID": "0badcafe:2"})
    assert fresh[0][1] == "hello" and fresh[0][2]["seq"] == feed.last_seq  # another run of the server


def test_a_malformed_last_event_id_is_a_clear_400(served):
    base, _ = served
    r = httpx.get(f"{base}/api/feed", headers={"Last-Event-ID": "12; drop"})
    assert r.status_code == 400
    assert r.json()["detail"].startswith("Last-Event-ID: ")


def test_the_feed_ring_says_when_notices_were_lost():
    feed = Feed(capacity=3)
    for n in range(5):
        feed.publish("status", {"n": n})
    notices, lost = feed.since(0)
    assert lost and [x.data["n"] for x in notices] == [2, 3, 4]
    notices, lost = feed.since(3)
    assert not lost and [x.seq for x in notices] == [4, 5]
    assert feed.since(5) == ([], False)
