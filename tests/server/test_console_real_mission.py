"""Console end to end with the real core mission on the `tjunction` scene: the API follows it live,
the 3D scene builds from its events, the results and downloads are there at the end and survive a
restart; abort and recall reach the real mission mid-flight."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import viser
from console_fixtures import free_port, make_client, wait_for, wait_until_ended  # noqa: F401
from fastapi.testclient import TestClient

from server.app import create_app
from server.scene3d import Scene3D
from server.schemas import TABLE_I_COLUMNS
from server.settings import Settings

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """One full semantic mission on tjunction, watched as the console would. Its first scans see most
    of the scene (every arm is within the camera's 10 m), so it is paced at twice real time to be
    watchable at all."""
    data = tmp_path_factory.mktemp("real") / "data"
    viser_server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    scene3d = Scene3D(viser_server)
    app = create_app(Settings(data_dir=data, default_scene="tjunction"), scene3d=scene3d)
    with TestClient(app, base_url="http://127.0.0.1") as client:
        mission_id = client.post("/api/missions", json={"scene": "tjunction", "strategy": "semantic",
                                                        "preset": "unlimited", "seed": 1, "speed": 2}).json()["id"]
        seen_times, seen_regions = set(), set()
        deadline = time.monotonic() + 400
        while time.monotonic() < deadline:
            body = client.get(f"/api/missions/{mission_id}").json()
            if body["status"]:
                seen_times.add(round(body["status"]["time_s"], 1))
            seen_regions.add(len(client.get(f"/api/missions/{mission_id}/graph").json()["nodes"]))
            if body["state"] != "running":
                break
            time.sleep(0.1)
        done = client.get(f"/api/missions/{mission_id}").json()
        yield {"client": client, "id": mission_id, "done": done, "times": seen_times, "regions": seen_regions,
               "scene3d": scene3d, "data": data}
    viser_server.stop()


def test_the_real_mission_explores_and_comes_home(flown):
    done = flown["done"]
    assert done["state"] == "finished", done
    assert done["end_reason"] == "explored"
    assert done["error"] is None, done["error"]
    assert done["metrics"]["returned_home"] is True
    assert done["metrics"]["coverage"] > 0.8
    home = [0.0, 0.0, 1.25]
    assert sum((a - b) ** 2 for a, b in zip(done["status"]["position"], home, strict=True)) < 0.5 ** 2
    assert len(flown["times"]) > 3  # the status moved on while we watched
    assert max(flown["regions"]) >= 3 and min(flown["regions"]) < max(flown["regions"])  # the graph grew


def test_the_last_decision_is_explained_per_region(flown):
    decision = flown["done"]["last_decision"]
    assert decision["formula"] in ("phi2", "phi3", "phi4", "none")
    regions = decision["explanation"]["regions"]
    assert regions and all(isinstance(r["sentence"], str) and r["sentence"] for r in regions.values())
    graph = flown["client"].get(f"/api/missions/{flown['id']}/graph").json()
    by_id = {n["id"]: n for n in graph["nodes"]}
    assert set(regions) <= set(by_id)
    some = next(iter(regions))
    assert by_id[some]["explanation"]["sentence"] == regions[some]["sentence"]
    assert {n["state"] for n in graph["nodes"]} <= {"current", "explored", "unexplored", "infeasible"}
    assert all(e["source"] in by_id and e["target"] in by_id for e in graph["edges"])


def test_report_has_the_table_i_row_and_curve(flown):
    report = flown["client"].get(f"/api/missions/{flown['id']}/report").json()
    assert set(report["table_row"]) == set(TABLE_I_COLUMNS)
    assert all(report["table_row"][k] is not None for k in TABLE_I_COLUMNS)
    assert report["table_row"]["exploration_time_s"] > 1
    times = [t for t, _ in report["coverage_curve"]]
    assert times == sorted(times) and len(times) >= 3


def test_downloads_of_the_real_mission(flown):
    client, mission_id = flown["client"], flown["id"]
    ply = client.get(f"/api/missions/{mission_id}/map.ply")
    assert ply.status_code == 200 and ply.content.startswith(b"ply")
    graphml = client.get(f"/api/missions/{mission_id}/graph.graphml")
    assert graphml.status_code == 200 and b"<graphml" in graphml.content
    events = client.get(f"/api/missions/{mission_id}/events.jsonl").text.splitlines()
    assert events[-1].startswith('{"kind": "end"') or '"kind":"end"' in events[-1] or '"end"' in events[-1]


def test_the_3d_scene_followed_the_real_events(flown):
    scene3d, client = flown["scene3d"], flown["client"]
    assert scene3d.flushes > 5
    assert len(scene3d._region_nodes) >= 3
    assert len(scene3d._pending.cloud) > 1000  # the fused cloud grew from the scans
    layers = {layer["name"]: layer["visible"] for layer in client.get("/api/scene3d/layers").json()}
    assert layers["mesh"] is False and layers["cloud"] is True  # the mesh is off by default
    r = client.put("/api/scene3d/layers/mesh", json={"visible": True})
    assert r.status_code == 200 and r.json()["visible"] is True
    assert scene3d._checkboxes["mesh"].value is True
    assert client.put("/api/scene3d/layers/walls", json={"visible": True}).status_code == 404


def test_records_of_the_real_mission_survive_a_restart(flown, make_client):  # noqa: F811
    again = make_client(data_dir=flown["data"])
    body = again.get(f"/api/missions/{flown['id']}").json()
    assert body["state"] == "finished"
    assert body["metrics"]["coverage"] == flown["done"]["metrics"]["coverage"]
    assert len(again.get(f"/api/missions/{flown['id']}/graph").json()["nodes"]) >= 3


def _flying_a_while(client: TestClient, mission_id: str, seconds: float) -> None:
    wait_for(lambda: (client.get(f"/api/missions/{mission_id}").json()["status"] or {}).get("time_s", 0)
             > seconds, timeout_s=120)


def test_abort_stops_the_real_mission_where_it_is(tmp_path: Path):
    app = create_app(Settings(data_dir=tmp_path / "abort", default_scene="tjunction"))
    with TestClient(app, base_url="http://127.0.0.1") as client:
        mission_id = client.post("/api/missions", json={"scene": "tjunction"}).json()["id"]
        _flying_a_while(client, mission_id, 5.0)
        assert client.post(f"/api/missions/{mission_id}/abort").json()["accepted"] is True
        done = wait_until_ended(client, mission_id, timeout_s=60)
        assert done["state"] == "aborted" and done["end_reason"] == "aborted"
        assert client.post(f"/api/missions/{mission_id}/abort").json()["accepted"] is False


def test_recall_brings_the_real_drone_home(tmp_path: Path):
    """In `mine` (exploring it takes minutes of simulated time) the recall comes while the drone still
    explores, however fast the runner paces the mission: in `tjunction` the drone turned home on its own
    7 s in, so a recall at 5 s could come after it."""
    app = create_app(Settings(data_dir=tmp_path / "recall", default_scene="mine"))
    with TestClient(app, base_url="http://127.0.0.1") as client:
        mission_id = client.post("/api/missions", json={"scene": "mine", "strategy": "nearest"}).json()["id"]
        _flying_a_while(client, mission_id, 5.0)
        assert client.post(f"/api/missions/{mission_id}/recall").json()["accepted"] is True
        done = wait_until_ended(client, mission_id, timeout_s=180)
        assert done["state"] == "finished" and done["end_reason"] == "recalled"
        assert done["metrics"]["returned_home"] is True
