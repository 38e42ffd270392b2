"""Console API: starting, following, aborting and recalling missions, results and errors, with the
scripted mission (fast and deterministic; test_console_real_mission.py flies the real one)."""

from __future__ import annotations

import json

from console_fixtures import client, make_client, scripted, wait_for, wait_until_ended  # noqa: F401


def _start(client, **body):  # noqa: F811
    return client.post("/api/missions", json={"scene": "tjunction", **body})


def test_a_mission_runs_to_its_end_with_state_graph_and_report(client):  # noqa: F811
    r = _start(client, strategy="frontier", seed=3)
    assert r.status_code == 201, r.text
    mission_id = r.json()["id"]
    assert r.json()["events_url"] == f"/api/missions/{mission_id}/events"
    done = wait_until_ended(client, mission_id)
    assert done["state"] == "finished" and done["end_reason"] == "explored"
    assert done["strategy"] == "frontier" and done["seed"] == 3 and done["scene"] == "tjunction"
    assert done["status"]["position"] == [0.0, 0.0, 1.25]  # home again
    assert done["metrics"]["coverage"] > 0.99
    assert done["last_decision"]["chosen"] == "rgn2" and done["last_decision"]["formula"] == "phi2"
    assert "nearest" in done["last_decision"]["explanation"]["regions"]["rgn2"]["sentence"]
    assert done["coverage_curve"][-1][1] > 0.99
    assert done["event_count"] > 100

    graph = client.get(f"/api/missions/{mission_id}/graph").json()
    nodes = {n["id"]: n for n in graph["nodes"]}
    assert set(nodes) == {"rgn1", "rgn2", "rgn3"}
    assert nodes["rgn2"]["state"] == "explored" and nodes["rgn3"]["state"] == "infeasible"
    assert nodes["rgn1"]["state"] == "current"
    assert nodes["rgn3"]["predicates"]["gas"] == "flammable"
    assert nodes["rgn3"]["explanation"]["reasons"] == ["rejected(rgn3,gas(flammable))"]
    assert nodes["rgn2"]["chosen"] is True
    assert {(e["source"], e["target"]) for e in graph["edges"]} == {("rgn1", "rgn2"), ("rgn1", "rgn3")}

    report = client.get(f"/api/missions/{mission_id}/report").json()
    assert report["table_row"]["exploration_time_s"] == 40 * 0.5
    assert report["table_row"]["volume_free_m3"] == 40.0
    assert report["coverage_curve"] == done["coverage_curve"]


def test_missions_list_newest_first(client):  # noqa: F811
    first = _start(client).json()["id"]
    wait_until_ended(client, first)
    second = _start(client, strategy="nearest").json()["id"]
    wait_until_ended(client, second)
    listed = client.get("/api/missions").json()
    assert [m["id"] for m in listed[:2]] == [second, first]
    assert listed[0]["strategy"] == "nearest"
    assert listed[1]["strategy"] == "tour"  # a request without a strategy flies the default


def test_only_one_mission_at_a_time(make_client):  # noqa: F811
    slow = make_client(factory=scripted(steps=400))
    first = _start(slow, speed=1).json()["id"]
    r = _start(slow)
    assert r.status_code == 409
    assert first in r.json()["detail"] and "one mission" in r.json()["detail"]
    assert slow.get("/api/health").json()["current_mission"] == first
    slow.post(f"/api/missions/{first}/abort")
    wait_until_ended(slow, first)
    assert _start(slow).status_code == 201


def test_abort_is_taken_between_steps_and_idempotent(make_client):  # noqa: F811
    slow = make_client(factory=scripted(steps=400))
    mission_id = _start(slow, speed=20).json()["id"]
    wait_for(lambda: (slow.get(f"/api/missions/{mission_id}").json()["status"] or {}).get("time_s", 0) > 1)
    first = slow.post(f"/api/missions/{mission_id}/abort")
    assert first.status_code == 200 and first.json()["accepted"] is True
    done = wait_until_ended(slow, mission_id)
    assert done["state"] == "aborted" and done["end_reason"] == "aborted"
    assert done["status"]["position"][0] > 0  # stopped where it was, not home
    again = slow.post(f"/api/missions/{mission_id}/abort")
    assert again.status_code == 200 and again.json()["accepted"] is False
    assert again.json()["state"] == "aborted"
    assert slow.post(f"/api/missions/{mission_id}/recall").json()["accepted"] is False


def test_recall_brings_the_drone_home(make_client):  # noqa: F811
    slow = make_client(factory=scripted(steps=400))
    mission_id = _start(slow, speed=20).json()["id"]
    wait_for(lambda: (slow.get(f"/api/missions/{mission_id}").json()["status"] or {}).get("time_s", 0) > 2)
    assert slow.post(f"/api/missions/{mission_id}/recall").json()["accepted"] is True
    assert slow.post(f"/api/missions/{mission_id}/recall").json()["accepted"] is True  # still flying: fine
    done = wait_until_ended(slow, mission_id)
    assert done["state"] == "finished" and done["end_reason"] == "recalled"
    assert done["status"]["position"] == [0.0, 0.0, 1.25]


def test_speed_paces_simulated_time(make_client):  # noqa: F811
    c = make_client(factory=scripted(steps=10, step_time_s=0.5))  # 10 s simulated
    import time

    t0 = time.monotonic()
    mission_id = _start(c, speed=10).json()["id"]
    wait_until_ended(c, mission_id)
    assert time.monotonic() - t0 >= 0.9  # 10 s at 10x: about one second, never faster


def test_bad_requests_name_the_field(client):  # noqa: F811
    cases = [
        ({"scene": "atlantis"}, "atlantis"),
        ({"scene": "tjunction", "strategy": "random"}, "strategy"),
        ({"scene": "tjunction", "preset": "problem-9"}, "preset"),
        ({"scene": "tjunction", "budget_s": -5}, "budget_s"),
        ({"scene": "tjunction", "preset": "unlimited", "budget_s": 100}, "preset or budget_s"),
        ({"scene": "tjunction", "speed": "fast"}, "speed"),
        ({"scene": "tjunction", "seed": -1}, "seed"),
        ({"scene": "tjunction", "colour": "red"}, "colour"),
        ({}, "scene"),
    ]
    for body, named in cases:
        r = client.post("/api/missions", json=body)
        assert r.status_code == 422, (body, r.text)
        assert named in r.json()["detail"], (body, r.json())
    r = client.post("/api/missions", content=b"{not json", headers={"content-type": "application/json"})
    assert r.status_code == 422 and isinstance(r.json()["detail"], str)


def test_unknown_mission_is_404_everywhere(client):  # noqa: F811
    for method, path in [("get", ""), ("post", "/abort"), ("post", "/recall"), ("get", "/graph"),
                         ("get", "/report"), ("get", "/map.ply"), ("get", "/graph.graphml"), ("get", "/events")]:
        r = getattr(client, method)(f"/api/missions/nope{path}")
        assert r.status_code == 404, (path, r.text)
        assert "nope" in r.json()["detail"]


def test_files_wait_for_the_end_and_unknown_files_are_404(make_client):  # noqa: F811
    slow = make_client(factory=scripted(steps=400))
    mission_id = _start(slow, speed=1).json()["id"]
    r = slow.get(f"/api/missions/{mission_id}/map.ply")
    assert r.status_code == 409 and "ends" in r.json()["detail"]
    assert slow.get(f"/api/missions/{mission_id}").json()["downloads"] == {}
    slow.post(f"/api/missions/{mission_id}/abort")
    wait_until_ended(slow, mission_id)
    r = slow.get(f"/api/missions/{mission_id}/secrets.txt")
    assert r.status_code == 404 and "map.ply" in r.json()["detail"]


def test_downloads_after_the_end(client):  # noqa: F811
    mission_id = _start(client).json()["id"]
    done = wait_until_ended(client, mission_id)
    assert done["error"] is None, done["error"]
    assert {"map.ply", "graph.graphml", "graph.json", "events.jsonl", "report"} <= set(done["downloads"])
    ply = client.get(f"/api/missions/{mission_id}/map.ply")
    assert ply.status_code == 200 and ply.content.startswith(b"ply")
    graphml = client.get(f"/api/missions/{mission_id}/graph.graphml")
    assert graphml.status_code == 200 and b"graphml" in graphml.content and b"rgn3" in graphml.content
    lines = client.get(f"/api/missions/{mission_id}/events.jsonl").text.splitlines()
    assert json.loads(lines[-1])["kind"] == "end"


def test_a_failing_mission_is_recorded_without_a_traceback(make_client):  # noqa: F811
    def broken(scene, config, preset=None):
        raise RuntimeError("sensor exploded")

    c = make_client(factory=broken)
    mission_id = _start(c).json()["id"]
    done = wait_until_ended(c, mission_id)
    assert done["state"] == "failed"
    assert done["error"] == "RuntimeError: sensor exploded"
    assert "Traceback" not in json.dumps(done)
    assert _start(c).status_code == 201  # the runner is free again
