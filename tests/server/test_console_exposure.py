"""Exposure: a page of another site cannot steer the console, on loopback too. A Host that is not this
server's (DNS rebinding) is refused, a cross-origin form POST or multipart upload is refused, and off
loopback the 3D view offers no input at all (viser's websocket takes no token)."""

from __future__ import annotations

import pytest
from console_fixtures import client, free_port, make_client, scripted, wait_until_ended  # noqa: F401 (fixtures)

EVIL = "http://evil.example"


@pytest.mark.parametrize("host", ["evil.example", "evil.example:8000", "127.0.0.1.nip.io", "localhost.evil.example"])
def test_a_host_that_is_not_this_server_is_refused(client, host):  # noqa: F811
    for method, path in (("get", "/api/health"), ("get", "/api/missions"), ("get", "/"),
                         ("post", "/api/missions")):
        r = getattr(client, method)(path, headers={"Host": host})
        assert r.status_code == 400, (method, path, r.text)
        assert r.json()["detail"].startswith("Host: ")


@pytest.mark.parametrize("host", ["127.0.0.1:8000", "localhost:8000", "[::1]:8000", "10.1.2.3", "LOCALHOST"])
def test_addresses_and_localhost_are_this_server(client, host):  # noqa: F811
    assert client.get("/api/health", headers={"Host": host}).status_code == 200


def test_an_allowed_host_name_is_accepted(make_client):  # noqa: F811
    c = make_client(allowed_hosts=("console.mine.lan",))
    assert c.get("/api/health", headers={"Host": "console.mine.lan:8000"}).status_code == 200
    assert c.get("/api/health", headers={"Host": "evil.example"}).status_code == 400


def test_a_cross_origin_form_post_cannot_abort_a_mission(make_client):  # noqa: F811
    c = make_client(factory=scripted(steps=400))
    mission_id = c.post("/api/missions", json={"scene": "tjunction", "speed": 1}).json()["id"]
    for headers in ({"Origin": EVIL}, {"Origin": "null"}, {"Sec-Fetch-Site": "cross-site"},
                    {"Sec-Fetch-Site": "same-site"}, {"Origin": "http://127.0.0.1:9999"}):
        r = c.post(f"/api/missions/{mission_id}/abort", content=b"",
                   headers={"Content-Type": "application/x-www-form-urlencoded", **headers})
        assert r.status_code == 403, (headers, r.text)
        assert r.json()["detail"].startswith("Origin: ")
    assert c.get(f"/api/missions/{mission_id}").json()["state"] == "running"
    start = c.post("/api/missions", content=b'{"scene": "tjunction"}',
                   headers={"Content-Type": "text/plain", "Origin": EVIL})
    assert start.status_code == 403
    same = c.post(f"/api/missions/{mission_id}/abort", headers={"Origin": "http://127.0.0.1",
                                                                 "Sec-Fetch-Site": "same-origin"})
    assert same.status_code == 200 and same.json()["accepted"] is True
    wait_until_ended(c, mission_id)


def test_a_cross_origin_multipart_upload_creates_nothing(client):  # noqa: F811
    text = b"name: planted\nnetwork: {nodes: {a: [0,0,1.25], b: [9,0,1.25]}, " \
           b"tunnels: [{from: a, to: b, width: 2.5, height: 2.5}]}\nstart: [2, 0, 1.25]\n"
    r = client.post("/api/scenes", files=[("files", ("scene.yaml", text))], headers={"Origin": EVIL})
    assert r.status_code == 403
    assert "planted" not in {s["name"] for s in client.get("/api/scenes").json()}
    ok = client.post("/api/scenes", files=[("files", ("scene.yaml", text))])  # no Origin: not a browser
    assert ok.status_code == 201


def test_reading_from_another_origin_is_left_to_the_browser(client):  # noqa: F811
    r = client.get("/api/missions", headers={"Origin": EVIL})
    assert r.status_code == 200 and "access-control-allow-origin" not in r.headers  # the browser hides it


def test_off_loopback_the_3d_view_offers_no_input():
    import viser

    from explorer.scene import load_scene
    from server.scene3d import Scene3D

    for read_only in (True, False):
        server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
        try:
            view = Scene3D(server, read_only=read_only)
            view.begin(load_scene("corridor"))
            inputs = server.gui._gui_input_handle_from_uuid
            if read_only:
                assert inputs == {} and view._checkboxes == {}
                assert view.set_layer_visible("cloud", False)["visible"] is False
                assert "Fused point cloud: hidden" in view._layer_list.content
            else:
                assert len(inputs) == len(view._checkboxes) + 2  # the layers, follow the drone, the cut-away slider
        finally:
            server.stop()

