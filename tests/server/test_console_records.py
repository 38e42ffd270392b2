"""Console: records survive a restart, an interrupted mission shows as such, the token guards the
mutating endpoints off loopback, and the live event stream."""

from __future__ import annotations

import json

from console_fixtures import client, make_client, scripted, wait_until_ended  # noqa: F401

from server.records import MissionRecord, Records
from server.settings import Settings, is_loopback, make_settings


def test_records_survive_a_restart(make_client, tmp_path):  # noqa: F811
    data = tmp_path / "shared"
    first = make_client(data_dir=data)
    mission_id = first.post("/api/missions", json={"scene": "tjunction", "seed": 7}).json()["id"]
    before = wait_until_ended(first, mission_id)
    first.__exit__(None, None, None)

    second = make_client(data_dir=data)
    after = second.get(f"/api/missions/{mission_id}").json()
    assert after["state"] == "finished" and after["seed"] == 7
    assert after["metrics"] == before["metrics"]
    assert after["coverage_curve"] == before["coverage_curve"]
    assert after["last_decision"] == before["last_decision"]
    graph = second.get(f"/api/missions/{mission_id}/graph").json()
    assert {n["id"] for n in graph["nodes"]} == {"rgn1", "rgn2", "rgn3"}
    assert [m["id"] for m in second.get("/api/missions").json()] == [mission_id]
    stored = Records(Settings(data_dir=data).records_path).get(mission_id)
    assert stored.graph is not None and "rgn3" in json.dumps(stored.graph)  # the core's own JSON


def test_a_mission_flying_when_the_server_died_shows_interrupted(make_client, tmp_path):  # noqa: F811
    data = tmp_path / "crashed"
    records = Records(Settings(data_dir=data).records_path)
    records.create(MissionRecord(id="m-crashed", scene="tjunction", strategy="semantic", preset=None,
                                 budget_s=None, speed=1.0, seed=0, state="running"))
    records.update("m-crashed", status={"phase": "exploring", "time_s": 12.0})
    c = make_client(data_dir=data)
    body = c.get("/api/missions/m-crashed").json()
    assert body["state"] == "interrupted"
    assert "stopped" in body["end_reason"]
    assert c.post("/api/missions/m-crashed/abort").json()["accepted"] is False
    assert c.post("/api/missions", json={"scene": "tjunction"}).status_code == 201  # not busy


def test_loopback_needs_no_token(client):  # noqa: F811
    assert client.post("/api/missions", json={"scene": "tjunction"}).status_code == 201


def test_off_loopback_the_mutating_endpoints_need_the_token(make_client):  # noqa: F811
    c = make_client(host="0.0.0.0", token="s3cret-token")
    assert c.get("/api/health").json()["token_required"] is True
    assert c.get("/api/scenes").status_code == 200  # reading needs no token
    r = c.post("/api/missions", json={"scene": "tjunction"})
    assert r.status_code == 401 and "token" in r.json()["detail"]
    bad = c.post("/api/missions", json={"scene": "tjunction"}, headers={"Authorization": "Bearer wrong"})
    assert bad.status_code == 401
    assert c.post("/api/scenes", files=[("files", ("scene.yaml", b"name: x"))]).status_code == 401
    good = c.post("/api/missions", json={"scene": "tjunction"}, headers={"Authorization": "Bearer s3cret-token"})
    assert good.status_code == 201
    mission_id = good.json()["id"]
    assert c.post(f"/api/missions/{mission_id}/abort").status_code == 401
    ok = c.post(f"/api/missions/{mission_id}/abort", headers={"X-Explorer-Token": "s3cret-token"})
    assert ok.status_code == 200


def test_settings_pick_a_token_off_loopback(monkeypatch):
    monkeypatch.delenv("EXPLORER_TOKEN", raising=False)
    assert make_settings("127.0.0.1").token is None
    generated = make_settings("0.0.0.0").token
    assert generated and len(generated) >= 20
    monkeypatch.setenv("EXPLORER_TOKEN", "from-env")
    assert make_settings("192.168.1.10").token == "from-env"
    assert make_settings("127.0.0.1").token is None
    assert is_loopback("::1") and is_loopback("localhost") and not is_loopback("0.0.0.0")


def _events(text: str) -> list[tuple[str, dict]]:
    out = []
    for block in text.split("\n\n"):
        fields = dict(line.split(": ", 1) for line in block.splitlines() if ": " in line and not line.startswith(":"))
        if "event" in fields:
            out.append((fields["event"], json.loads(fields["data"])))
    return out


def test_live_stream_follows_the_mission_to_its_end(make_client):  # noqa: F811
    c = make_client(factory=scripted(steps=30))
    mission_id = c.post("/api/missions", json={"scene": "tjunction", "speed": 50}).json()["id"]
    with c.stream("GET", f"/api/missions/{mission_id}/events") as r:
        assert r.headers["content-type"].startswith("text/event-stream")
        text = "".join(r.iter_text())
    events = _events(text)
    kinds = [k for k, _ in events]
    assert kinds[0] == "status" and kinds[-2:] == ["end", "close"]
    assert {"scan", "map_update", "frontiers", "region", "decision", "plan", "move"} <= set(kinds)
    seqs = [e["seq"] for k, e in events if k != "close"]
    assert seqs == list(range(len(seqs)))
    scan = next(e for k, e in events if k == "scan")
    assert scan["points"] == 2 and len(scan["origin"]) == 3  # light: a count, not the points


def test_stream_replays_a_finished_mission_from_a_sequence_number(client):  # noqa: F811
    mission_id = client.post("/api/missions", json={"scene": "tjunction"}).json()["id"]
    done = wait_until_ended(client, mission_id)
    text = client.get(f"/api/missions/{mission_id}/events?since=10").text
    events = _events(text)
    assert events[0][1]["seq"] == 10
    assert events[-1][0] == "close"
    assert len(events) - 1 == done["event_count"] - 10
    resumed = _events(client.get(f"/api/missions/{mission_id}/events", headers={"Last-Event-ID": "20"}).text)
    assert resumed[0][1]["seq"] == 21


def test_a_crash_mid_flight_keeps_what_was_recorded(make_client, tmp_path, monkeypatch):  # noqa: F811
    import server.runner as runner_module

    monkeypatch.setattr(runner_module, "RECORD_PERIOD_S", 0.1)
    data = tmp_path / "midflight"
    flying = make_client(factory=scripted(steps=400), data_dir=data)
    mission_id = flying.post("/api/missions", json={"scene": "tjunction", "speed": 20}).json()["id"]

    def recorded() -> bool:
        stored = Records(Settings(data_dir=data).records_path).get(mission_id)
        return bool(stored.graph_view and stored.coverage_curve and stored.status["time_s"] > 1)

    from console_fixtures import wait_for

    wait_for(recorded)
    after_crash = make_client(data_dir=data)  # a new server on the same data dir: the old one "died"
    body = after_crash.get(f"/api/missions/{mission_id}").json()
    assert body["state"] == "interrupted"
    assert body["status"]["time_s"] > 1 and body["coverage_curve"]
    assert {n["id"] for n in after_crash.get(f"/api/missions/{mission_id}/graph").json()["nodes"]} == \
        {"rgn1", "rgn2", "rgn3"}
    flying.post(f"/api/missions/{mission_id}/abort")
