"""Hostile mission requests: numbers that would hold the runner are refused, a mission that flies too
long is cut off so later starts are not refused forever, and odd stream headers are 4xx, not 500."""

from __future__ import annotations

import time

import pytest
from console_fixtures import client, make_client, scripted, wait_until_ended  # noqa: F401 (fixtures)


def _start(c, **body):
    return c.post("/api/missions", json={"scene": "tjunction", **body})


@pytest.mark.parametrize(("body", "named"), [
    ({"speed": 1.175494351e-38}, "speed"),
    ({"speed": 0.05}, "speed"),
    ({"speed": 1e6}, "speed"),
    ({"speed": "1"}, "speed"),
    ({"budget_s": 1e-300}, "budget_s"),
    ({"seed": 10**400}, "seed"),
    ({"seed": True}, "seed"),
    ({"strategy": "random"}, "strategy"),
    ({"scene": "../etc"}, "scene"),
    ({"preset": "a b"}, "preset"),
])
def test_numbers_that_would_hold_the_runner_are_refused(client, body, named):  # noqa: F811
    r = _start(client, **body)
    assert r.status_code == 422, r.text
    detail = r.json()["detail"]
    assert isinstance(detail, str) and detail.startswith(named), detail
    assert client.get("/api/health").json()["mission_running"] is False


@pytest.mark.parametrize("value", [b"NaN", b"Infinity", b"1e400", b"-1e400"])
def test_nan_and_infinity_in_a_json_body_are_refused(client, value):  # noqa: F811
    r = client.post("/api/missions", content=b'{"scene": "tjunction", "budget_s": ' + value + b"}",
                    headers={"content-type": "application/json"})
    assert r.status_code == 422 and r.json()["detail"].startswith("budget_s"), r.text


def test_speed_zero_and_null_fly_as_fast_as_possible(client):  # noqa: F811
    for speed in (0, None):
        r = _start(client, speed=speed)
        assert r.status_code == 201, r.text
        assert wait_until_ended(client, r.json()["id"])["state"] == "finished"


def test_a_mission_that_flies_too_long_is_cut_off_and_the_runner_is_free_again(make_client):  # noqa: F811
    c = make_client(factory=scripted(steps=100_000), max_mission_wall_s=1.0)
    first = _start(c, speed=0.1).json()["id"]  # 100,000 half-second steps at a tenth of real time
    assert _start(c).status_code == 409
    done = wait_until_ended(c, first, timeout_s=30)
    assert done["state"] == "aborted" and "wall time" in done["error"]
    second = _start(c)
    assert second.status_code == 201
    wait_until_ended(c, second.json()["id"])


@pytest.mark.parametrize("header", ["²", "١٢", "12a", "-1", "9" * 40, " "])
def test_an_odd_last_event_id_is_a_400_not_a_500(client, header):  # noqa: F811
    mission_id = _start(client).json()["id"]
    wait_until_ended(client, mission_id)
    try:
        raw = header.encode("latin-1")  # the byte b'\xb2' reads as '²', which str.isdigit() accepts
    except UnicodeEncodeError:
        raw = header.encode()
    r = client.get(f"/api/missions/{mission_id}/events", headers={"Last-Event-ID": raw})
    if header.strip():
        assert r.status_code == 400, r.text
        assert r.json()["detail"].startswith("Last-Event-ID")
    else:
        assert r.status_code == 200


def test_a_good_last_event_id_resumes_after_it(client):  # noqa: F811
    mission_id = _start(client).json()["id"]
    wait_until_ended(client, mission_id)
    r = client.get(f"/api/missions/{mission_id}/events", headers={"Last-Event-ID": "5"})
    assert r.status_code == 200
    first_id = next(line for line in r.text.splitlines() if line.startswith("id: "))
    assert first_id == "id: 6"


def test_since_out_of_range_is_a_422(client):  # noqa: F811
    mission_id = _start(client).json()["id"]
    wait_until_ended(client, mission_id)
    for since in ("-1", "9" * 400):
        r = client.get(f"/api/missions/{mission_id}/events", params={"since": since})
        assert r.status_code == 422 and r.json()["detail"].startswith("since"), r.text


def test_the_mission_list_limit_is_bounded(client):  # noqa: F811
    assert client.get("/api/missions", params={"limit": "9" * 400}).status_code == 422
    assert client.get("/api/missions", params={"limit": 0}).status_code == 422
    assert client.get("/api/missions", params={"limit": 500}).status_code == 200


def test_health_answers_quickly_while_a_mission_flies(make_client):  # noqa: F811
    c = make_client(factory=scripted(steps=400))
    mission_id = _start(c, speed=20).json()["id"]
    worst = 0.0
    for _ in range(20):
        t0 = time.monotonic()
        assert c.get("/api/health").status_code == 200
        worst = max(worst, time.monotonic() - t0)
    c.post(f"/api/missions/{mission_id}/abort")
    wait_until_ended(c, mission_id)
    assert worst < 1.0
