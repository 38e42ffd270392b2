"""Console API: health, scenes (bundled and uploaded), previews and upload validation."""

from __future__ import annotations

import io

import trimesh
from console_fixtures import client, make_client  # noqa: F401 (fixtures)

GOOD_YAML = """name: {name}
description: a box room uploaded by a test
mesh: room.obj
start: [0, 0, 1.5]
missions:
  short: {{budget_s: 60}}
"""


def _room_obj() -> bytes:
    room = trimesh.creation.box(extents=(8.0, 4.0, 3.0))
    room.apply_translation((0.0, 0.0, 1.5))
    buf = io.BytesIO()
    room.export(buf, file_type="obj")
    return buf.getvalue()


def _upload(client, files):  # noqa: F811
    return client.post("/api/scenes", files=[("files", (name, data)) for name, data in files])


def test_health_says_ok_and_which_scene(client):  # noqa: F811
    body = client.get("/api/health").json()
    assert body["status"] == "ok"
    assert body["mission_running"] is False and body["current_mission"] is None
    assert body["default_scene"] == "tjunction"
    assert body["token_required"] is False


def test_scenes_lists_bundled_with_presets(client):  # noqa: F811
    scenes = {s["name"]: s for s in client.get("/api/scenes").json()}
    assert {"tjunction", "corridor", "mine"} <= set(scenes)
    assert scenes["tjunction"]["origin"] == "bundled"
    assert [p["name"] for p in scenes["mine"]["presets"]] == ["problem-1", "problem-2", "problem-3", "problem-4"]
    assert scenes["mine"]["presets"][1]["budget_s"] == 165


def test_scene_detail_has_ground_truth_volume(client):  # noqa: F811
    body = client.get("/api/scenes/tjunction").json()
    assert body["start"] == [0.0, 0.0, 1.25]
    assert body["mesh_triangles"] > 100
    # three arms of about 8 m, 2.5 m x 2.5 m: well over 100 m3, well under the bounding box
    box = 1.0
    for lo, hi in zip(body["bounds_min"], body["bounds_max"], strict=True):
        box *= hi - lo
    assert 100 < body["reachable_free_volume_m3"] < 0.5 * box
    assert body["feasible_free_volume_m3"] == body["reachable_free_volume_m3"]  # no hazards in tjunction


def test_scene_preview_is_a_png(client):  # noqa: F811
    r = client.get("/api/scenes/tjunction/preview.png")
    assert r.status_code == 200
    assert r.headers["content-type"] == "image/png"
    assert r.content[:8] == b"\x89PNG\r\n\x1a\n"


def test_unknown_scene_is_404_naming_it(client):  # noqa: F811
    r = client.get("/api/scenes/atlantis")
    assert r.status_code == 404
    assert "atlantis" in r.json()["detail"] and "tjunction" in r.json()["detail"]
    assert client.get("/api/scenes/atlantis/preview.png").status_code == 404


def test_scene_name_with_odd_characters_is_refused(client):  # noqa: F811
    r = client.get("/api/scenes/bad name!")
    assert r.status_code == 422
    assert r.json()["detail"] == "name: expected a name of letters, digits, '-' and '_' (at most 64), got 'bad name!'"


def test_upload_a_valid_scene_then_use_it(client):  # noqa: F811
    r = _upload(client, [("scene.yaml", GOOD_YAML.format(name="room").encode()), ("room.obj", _room_obj())])
    assert r.status_code == 201, r.text
    assert r.json()["name"] == "room" and r.json()["origin"] == "uploaded"
    assert {"name": "short", "budget_s": 60.0} in r.json()["presets"]
    listed = {s["name"]: s["origin"] for s in client.get("/api/scenes").json()}
    assert listed["room"] == "uploaded"
    detail = client.get("/api/scenes/room").json()
    assert detail["bounds_max"] == [4.0, 2.0, 3.0]
    again = _upload(client, [("scene.yaml", GOOD_YAML.format(name="room").encode()), ("room.obj", _room_obj())])
    assert again.status_code == 409 and "room" in again.json()["detail"]


def test_upload_refuses_bad_yaml(client):  # noqa: F811
    r = _upload(client, [("scene.yaml", b"name: [unclosed\n  start: 1"), ("room.obj", _room_obj())])
    assert r.status_code == 422
    assert "not valid YAML" in r.json()["detail"]


def test_upload_refuses_missing_mesh(client):  # noqa: F811
    r = _upload(client, [("scene.yaml", GOOD_YAML.format(name="room2").encode())])
    assert r.status_code == 422
    assert "mesh" in r.json()["detail"] and "room.obj" in r.json()["detail"]


def test_upload_refuses_a_field_the_loader_rejects(client):  # noqa: F811
    text = GOOD_YAML.format(name="room3").replace("start: [0, 0, 1.5]", "start: [50, 0, 1.5]")
    r = _upload(client, [("scene.yaml", text.encode()), ("room.obj", _room_obj())])
    assert r.status_code == 422
    assert "start" in r.json()["detail"]
    assert "room3" not in {s["name"] for s in client.get("/api/scenes").json()}


def test_upload_refuses_oversized_files(make_client):  # noqa: F811
    small = make_client(max_upload_bytes=2000)
    r = _upload(small, [("scene.yaml", GOOD_YAML.format(name="big").encode()), ("room.obj", b"v 0 0 0\n" * 1000)])
    assert r.status_code == 413
    assert "limit" in r.json()["detail"]


def test_upload_refuses_path_traversal(client):  # noqa: F811
    r = _upload(client, [("../scene.yaml", GOOD_YAML.format(name="x").encode()), ("room.obj", _room_obj())])
    assert r.status_code == 422 and "file name" in r.json()["detail"]
    r = _upload(client, [("scene.yaml", GOOD_YAML.format(name="../../etc").encode()), ("room.obj", _room_obj())])
    assert r.status_code == 422 and "name" in r.json()["detail"]
    text = GOOD_YAML.format(name="sneaky").replace("mesh: room.obj", "mesh: ../../../etc/passwd")
    r = _upload(client, [("scene.yaml", text.encode()), ("room.obj", _room_obj())])
    assert r.status_code == 422 and "mesh" in r.json()["detail"]


def test_upload_refuses_a_bundled_name(client):  # noqa: F811
    r = _upload(client, [("scene.yaml", GOOD_YAML.format(name="tjunction").encode()), ("room.obj", _room_obj())])
    assert r.status_code == 409
    assert "bundled" in r.json()["detail"]


def test_api_docs_work_offline_and_the_page_is_served(client):  # noqa: F811
    docs = client.get("/docs")
    assert docs.status_code == 200 and "/openapi.json" in docs.text and "cdn" not in docs.text.lower()
    paths = client.get("/openapi.json").json()["paths"]
    assert {"/api/health", "/api/scenes", "/api/missions", "/api/missions/{mission_id}/events"} <= set(paths)
    page = client.get("/")
    assert page.status_code == 200 and 'src="js/app.js"' in page.text
    assert client.get("/js/app.js").status_code == 200
    missing = client.get("/api/nothing-here")
    assert missing.status_code == 404 and missing.json() == {"detail": "Not Found"}
