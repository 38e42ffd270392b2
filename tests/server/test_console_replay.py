"""Replay from the recording: a finished mission's timeline and its state at a moment (REST), the 3D
view drawn at that moment, an interrupted mission replayed from its torn recording, and the errors."""

from __future__ import annotations

import pytest
import viser
from console_fixtures import BASE_URL, client, free_port, make_client, scripted, wait_until_ended  # noqa: F401
from fastapi.testclient import TestClient

from server.app import create_app
from server.scene3d import Scene3D
from server.settings import Settings


@pytest.fixture
def with_3d(tmp_path):
    viser_server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    scene3d = Scene3D(viser_server)
    app = create_app(Settings(data_dir=tmp_path / "data", default_scene="tjunction"),
                     mission_factory=scripted(steps=12), scene3d=scene3d)
    with TestClient(app, base_url=BASE_URL) as test_client:
        yield test_client, scene3d
    viser_server.stop()


def _fly(api: TestClient, **body) -> str:
    mission_id = api.post("/api/missions", json={"scene": "tjunction", "strategy": "semantic", "speed": 0,
                                                    **body}).json()["id"]
    wait_until_ended(api, mission_id)
    return mission_id


def test_the_timeline_marks_decisions_phases_and_the_end(client):  # noqa: F811
    mission_id = _fly(client)
    timeline = client.get(f"/api/missions/{mission_id}/timeline")
    assert timeline.status_code == 200, timeline.text
    body = timeline.json()
    assert body["duration_s"] == pytest.approx(20.0)  # 40 steps of 0.5 s, out and back
    assert not body["torn"] and body["end_reason"] == "explored"
    kinds = [m["kind"] for m in body["marks"]]
    assert "decision" in kinds and "phase" in kinds and kinds[-1] == "end"
    assert any("phi2" in m["label"] and "rgn2" in m["label"] for m in body["marks"])
    metrics = client.get(f"/api/missions/{mission_id}").json()["metrics"]
    assert body["coverage_curve"][-1][1] == pytest.approx(metrics["coverage"])
    assert "mission.mcap" in client.get(f"/api/missions/{mission_id}").json()["downloads"]


def test_a_frame_is_the_mission_as_it_was_then(client):  # noqa: F811
    mission_id = _fly(client)
    early = client.get(f"/api/missions/{mission_id}/frame", params={"t": 3}).json()
    late = client.get(f"/api/missions/{mission_id}/frame", params={"t": 6}).json()
    end = client.get(f"/api/missions/{mission_id}/frame", params={"t": 10_000}).json()
    assert early["time_s"] == 3 and end["time_s"] == pytest.approx(20.0)  # clamped to the recording
    assert early["status"]["position"][0] == pytest.approx(late["status"]["position"][0] - 3.0)  # 1 m/s
    assert early["points"] < late["points"]
    assert early["last_decision"]["chosen"] == "rgn2"
    assert early["graph"]["nodes"] and early["coverage_curve"][-1][0] <= 3
    assert early["status"]["phase"] == "exploring" and end["status"]["phase"] in ("returning", "ended")
    assert len(early["coverage_curve"]) < len(end["coverage_curve"])


def test_the_3d_view_shows_a_replayed_moment(with_3d):
    api, scene3d = with_3d
    mission_id = _fly(api)
    shown = api.put("/api/scene3d/replay", json={"mission_id": mission_id, "time_s": 4.0})
    assert shown.status_code == 200, shown.text
    assert shown.json()["time_s"] == 4.0
    drone = scene3d._handles["drone"].position
    assert drone[0] == pytest.approx(shown.json()["status"]["position"][0])
    assert scene3d._handles["trajectory"].visible and scene3d._handles["cloud"].visible
    assert set(scene3d._region_nodes) == {"rgn1", "rgn2", "rgn3"}
    later = api.put("/api/scene3d/replay", json={"mission_id": mission_id, "time_s": 8.0}).json()
    assert scene3d._handles["drone"].position[0] == pytest.approx(later["status"]["position"][0])
    assert later["points"] > shown.json()["points"]


def test_replay_errors_name_the_problem(make_client, tmp_path):  # noqa: F811
    api = make_client(factory=scripted(steps=400, step_time_s=0.5))
    assert api.get("/api/missions/nope/timeline").status_code == 404
    mission_id = api.post("/api/missions", json={"scene": "tjunction", "strategy": "semantic",
                                                    "speed": 1}).json()["id"]
    flying = api.get(f"/api/missions/{mission_id}/timeline")
    assert flying.status_code == 409 and "still flying" in flying.json()["detail"]
    api.post(f"/api/missions/{mission_id}/abort")
    wait_until_ended(api, mission_id)
    assert api.get(f"/api/missions/{mission_id}/frame", params={"t": -1}).status_code == 422
    no_3d = api.put("/api/scene3d/replay", json={"mission_id": mission_id, "time_s": 1})
    assert no_3d.status_code == 404 and "3D view" in no_3d.json()["detail"]
    other = _fly(api)
    recording = tmp_path / "data" / "missions" / other / "mission.mcap"
    recording.write_bytes(b"garbage")
    bad = api.get(f"/api/missions/{other}/timeline")
    assert bad.status_code == 404 and "not a mission recording" in bad.json()["detail"]


def test_an_interrupted_mission_replays_its_torn_recording(make_client, tmp_path):  # noqa: F811
    api = make_client()
    mission_id = _fly(api)
    recording = tmp_path / "data" / "missions" / mission_id / "mission.mcap"
    data = recording.read_bytes()
    recording.write_bytes(data[: len(data) * 2 // 3])  # as a crash leaves it
    body = api.get(f"/api/missions/{mission_id}/timeline").json()
    assert body["torn"] is True and 0 < body["duration_s"] <= 20.0
