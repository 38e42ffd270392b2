"""Hostile uploads: a scene too costly is refused before it is meshed, a body over the limit is cut off
while it streams (chunked, no Content-Length), ten uploads of one name at once give one 201 and nine
409, and a refused upload leaves nothing behind: no file in the data dir, no cache entry, nothing in
the user's cache folder. Caches live under the data dir, within their cap."""

from __future__ import annotations

import socket
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from urllib.parse import urlsplit

import pytest
from console_fixtures import client, live_server, make_client  # noqa: F401 (fixtures)

from explorer.common import disk_cache
from explorer.scene import loader as scene_loader

NETWORK_YAML = """name: {name}
network:
  nodes: {{a: [0, 0, 1.25], b: [10, 0, 1.25]}}
  tunnels: [{{from: a, to: b, width: 2.5, height: 2.5}}]
start: [{start_x}, 0, 1.25]
"""
LONG_TUNNEL = """name: long
network:
  nodes: {a: [0, 0, 10], b: [2000, 0, 10]}
  tunnels: [{from: a, to: b, width: 20, height: 20}]
start: [5, 0, 10]
"""


@pytest.fixture
def outside_cache(tmp_path, monkeypatch):
    """The cache folder a process would use without the console's data dir: it must stay empty."""
    folder = tmp_path / "user-cache"
    monkeypatch.setenv("EXPLORER_CACHE_DIR", str(folder))
    return folder


def _upload(c, text: str, name: str = "scene.yaml"):
    return c.post("/api/scenes", files=[("files", (name, text.encode()))])


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file()) if folder.exists() else []


def test_the_2km_tunnel_is_refused_naming_the_limit_and_the_field(client):  # noqa: F811
    t0 = time.monotonic()
    r = _upload(client, LONG_TUNNEL)
    assert r.status_code == 422
    assert "network" in r.json()["detail"] and "max_extent_m" in r.json()["detail"]
    assert time.monotonic() - t0 < 5.0  # refused before meshing (it took 11 s, then 60 s and 6 GB for its detail)
    assert client.get("/api/health").status_code == 200


def test_a_sensor_of_millions_of_rays_is_refused(client):  # noqa: F811
    text = NETWORK_YAML.format(name="fine", start_x=2) + "sensor: {h_res_deg: 0.01, v_res_deg: 0.01}\n"
    r = _upload(client, text)
    assert r.status_code == 422 and "max_rays_per_scan" in r.json()["detail"]


def test_a_refused_upload_leaves_nothing_behind(make_client, tmp_path, outside_cache):  # noqa: F811
    c = make_client()
    data = tmp_path / "data"
    before = _files(data)
    memo_before = set(scene_loader._MESH_MEMO)
    r = _upload(c, NETWORK_YAML.format(name="inrock", start_x=40))  # meshed, then refused: start in rock
    assert r.status_code == 422 and "start" in r.json()["detail"]
    assert [f for f in _files(data) if not f.startswith("records.sqlite")] == \
        [f for f in before if not f.startswith("records.sqlite")]
    assert not list((data / "scenes").iterdir())
    assert set(scene_loader._MESH_MEMO) == memo_before
    assert _files(outside_cache) == []


def test_caches_live_under_the_data_dir(make_client, tmp_path, outside_cache):  # noqa: F811
    c = make_client()
    r = _upload(c, NETWORK_YAML.format(name="short", start_x=2))
    assert r.status_code == 201, r.text
    assert c.get("/api/scenes/short").json()["reachable_free_volume_m3"] > 10
    assert c.get("/api/scenes/short/preview.png").status_code == 200
    cached = _files(tmp_path / "data" / "cache")
    assert any(name.startswith("ground-truth/") for name in cached)
    assert any(name.endswith(".preview.png") for name in cached)
    assert _files(outside_cache) == []


def test_the_cache_stays_within_its_cap(make_client, tmp_path, outside_cache):  # noqa: F811
    cap = 150_000
    c = make_client(max_cache_bytes=cap)
    for i in range(4):
        assert _upload(c, NETWORK_YAML.format(name=f"s{i}", start_x=2 + i)).status_code == 201
        assert c.get(f"/api/scenes/s{i}").status_code == 200
        assert c.get(f"/api/scenes/s{i}/preview.png").status_code == 200
        assert disk_cache.used_bytes(tmp_path / "data" / "cache") <= cap
    assert c.get("/api/scenes/s0").json()["reachable_free_volume_m3"] > 10  # evicted, computed again


def test_the_number_of_uploaded_scenes_is_capped(make_client):  # noqa: F811
    c = make_client(max_uploaded_scenes=2)
    assert [_upload(c, NETWORK_YAML.format(name=f"n{i}", start_x=2)).status_code for i in range(2)] == [201, 201]
    r = _upload(c, NETWORK_YAML.format(name="n2", start_x=2))
    assert r.status_code == 507 and "max_uploaded_scenes" in r.json()["detail"]


def test_ten_simultaneous_uploads_of_one_name_give_one_201_and_nine_409(client):  # noqa: F811
    text = NETWORK_YAML.format(name="race", start_x=2)
    barrier = threading.Barrier(10)

    def upload(_: int) -> int:
        barrier.wait()
        return _upload(client, text).status_code

    with ThreadPoolExecutor(10) as pool:
        codes = sorted(pool.map(upload, range(10)))
    assert codes == [201] + [409] * 9
    assert [s["name"] for s in client.get("/api/scenes").json()].count("race") == 1


def test_a_declared_body_over_the_limit_is_refused_unread(make_client):  # noqa: F811
    c = make_client(max_upload_bytes=10_000)
    r = c.post("/api/scenes", content=b"x" * 200_000, headers={"content-type": "multipart/form-data; boundary=b"})
    assert r.status_code == 413 and "limit" in r.json()["detail"]
    r = c.post("/api/missions", content=b"{" + b" " * 100_000 + b"}", headers={"content-type": "application/json"})
    assert r.status_code == 413 and "body" in r.json()["detail"]


def _send_chunked(url: str, path: str, content_type: str, head: bytes, chunk: bytes, max_bytes: int
                  ) -> tuple[int, bytes]:
    """POST with Transfer-Encoding: chunked and no Content-Length: `head`, then `chunk` after chunk
    until the server answers or `max_bytes` were sent. Returns (bytes sent, the response's first bytes)."""
    parts = urlsplit(url)
    sock = socket.create_connection((parts.hostname, parts.port), timeout=10)
    sock.sendall(f"POST {path} HTTP/1.1\r\nHost: 127.0.0.1:{parts.port}\r\nContent-Type: {content_type}\r\n"
                 "Transfer-Encoding: chunked\r\n\r\n".encode())
    sock.sendall(f"{len(head):x}\r\n".encode() + head + b"\r\n")
    sent = len(head)
    sock.setblocking(False)
    answer = b""
    try:
        while sent < max_bytes:
            try:
                answer += sock.recv(65536)
                if answer:
                    break
            except BlockingIOError:
                pass
            try:
                sock.setblocking(True)
                sock.sendall(f"{len(chunk):x}\r\n".encode() + chunk + b"\r\n")
                sent += len(chunk)
            except OSError:  # the server closed the connection after answering
                break
            finally:
                sock.setblocking(False)
        sock.setblocking(True)
        sock.settimeout(10)
        while not _complete(answer):
            more = sock.recv(65536)
            if not more:
                break
            answer += more
    finally:
        sock.close()
    return sent, answer


def _complete(answer: bytes) -> bool:
    head, sep, body = answer.partition(b"\r\n\r\n")
    if not sep:
        return False
    for line in head.split(b"\r\n"):
        if line.lower().startswith(b"content-length:"):
            return len(body) >= int(line.split(b":")[1])
    return True


def test_a_chunked_upload_is_cut_off_at_the_limit_while_it_streams(tmp_path):
    from console_fixtures import scripted

    from server.app import create_app
    from server.settings import Settings

    limit = 200_000
    app = create_app(Settings(data_dir=tmp_path / "data", default_scene="tjunction", max_upload_bytes=limit),
                     mission_factory=scripted())
    with live_server(app) as url:
        head = (b'--xyz\r\nContent-Disposition: form-data; name="files"; filename="room.obj"\r\n'
                b"Content-Type: application/octet-stream\r\n\r\n")
        sent, answer = _send_chunked(url, "/api/scenes", "multipart/form-data; boundary=xyz", head,
                                     b"v 0 0 0\n" * 2048, max_bytes=50 * 1024 * 1024)
    assert answer.startswith(b"HTTP/1.1 413"), answer[:200]
    assert b"limit of" in answer
    # the server stopped reading at the limit (plus the framing allowance and what was in flight),
    # not after the 50 MB the client was ready to send
    assert sent < limit + 64 * 1024 + 4 * 1024 * 1024, sent


def test_fuzzed_uploads_are_answered_4xx_or_201_never_500(tmp_path):
    from fastapi.testclient import TestClient
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    from server.app import create_app
    from server.settings import Settings

    app = create_app(Settings(data_dir=tmp_path / "data", default_scene="tjunction", max_upload_bytes=4096))
    names = st.one_of(st.sampled_from(["scene.yaml", "room.obj", "a.yml", "../x.yaml", "", ".hidden", "s.YAML"]),
                      st.text(max_size=20))
    bodies = st.one_of(st.binary(max_size=600), st.sampled_from([
        NETWORK_YAML.format(name="fz", start_x=2).encode(), LONG_TUNNEL.encode(), b"name: [\n", b"\xff\xfe",
        b"name: x\nmesh: room.obj\nstart: [0, 0, 1]\n", b"x" * 5000]))

    with TestClient(app, base_url="http://127.0.0.1") as c:
        @settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
        @given(st.lists(st.tuples(names, bodies), min_size=0, max_size=4))
        def upload(parts):
            files = [("files", (name, data)) for name, data in parts]
            r = c.post("/api/scenes", files=files) if files else c.post("/api/scenes", data={"other": "x"})
            assert r.status_code in (201, 400, 409, 413, 422), r.text
            assert isinstance(r.json()["detail" if r.status_code != 201 else "name"], str)

        upload()
        assert not [p for p in (tmp_path / "data" / "scenes").iterdir() if p.name.startswith(".incoming")]
