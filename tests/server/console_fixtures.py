"""Fixtures for the console API tests: an app on a temporary data dir, with the scripted mission
(fast, deterministic) or the real one. Test files import the fixtures from here (no conftest.py, so
no clash with other packages' test folders)."""

from __future__ import annotations

import contextlib
import functools
import socket
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

sys.path.insert(0, str(Path(__file__).parent))

from scripted_mission import ScriptedMission  # noqa: E402

from server.app import create_app  # noqa: E402
from server.settings import Settings  # noqa: E402

BASE_URL = "http://127.0.0.1"  # TestClient's default Host, testserver, is no name of this server


def free_port() -> int:
    """A loopback TCP port nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def scripted(steps: int = 20, step_time_s: float = 0.5) -> Callable:
    return functools.partial(ScriptedMission, steps=steps, step_time_s=step_time_s)


@pytest.fixture
def make_client(tmp_path: Path) -> Iterator[Callable[..., TestClient]]:
    """make_client(factory=..., **settings) -> a started TestClient; all are closed at the end."""
    clients: list[TestClient] = []

    def make(factory: Callable | None = None, data_dir: Path | None = None, **settings: object) -> TestClient:
        cfg = Settings(data_dir=data_dir or tmp_path / "data", default_scene="tjunction", **settings)
        app = create_app(cfg, mission_factory=factory or scripted())
        client = TestClient(app, base_url=BASE_URL)
        client.__enter__()
        clients.append(client)
        return client

    yield make
    for client in clients:
        client.__exit__(None, None, None)


@pytest.fixture
def client(make_client: Callable[..., TestClient]) -> TestClient:
    return make_client()


def wait_until_ended(client: TestClient, mission_id: str, timeout_s: float = 60.0) -> dict:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        body = client.get(f"/api/missions/{mission_id}").json()
        if body["state"] != "running":
            return body
        time.sleep(0.05)
    raise AssertionError(f"mission {mission_id} still running after {timeout_s} s")


def wait_for(predicate: Callable[[], bool], timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError("condition not met in time")


@contextlib.contextmanager
def live_server(app: object) -> Iterator[str]:
    """`app` served by uvicorn in a thread on a free loopback port: yields its base URL. For the tests
    that need a real socket (a chunked body sent as it is read, schemathesis, the soak)."""
    import threading

    import uvicorn

    port = free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))  # type: ignore[arg-type]
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        if time.monotonic() > deadline or not thread.is_alive():
            raise AssertionError("uvicorn did not start")
        time.sleep(0.02)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(15)
