"""Fixtures for the browser tests: the whole console (uvicorn + viser + runner) on free loopback ports,
headless Chromium (/usr/bin/chromium; no browser is downloaded) and pages closed after each test.
Test files import them from here (no conftest.py, so no clash with other packages' test folders)."""

from __future__ import annotations

import re
import socket
import threading
import time
from pathlib import Path

import pytest
import uvicorn
import viser

from server.app import create_app
from server.scene3d import Scene3D
from server.settings import Settings

playwright_api = pytest.importorskip("playwright.sync_api")

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--no-first-run"]
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def console_url(tmp_path_factory):
    """The whole console (uvicorn + viser + runner) on free loopback ports, as `explorer serve` runs it."""
    if not Path(CHROMIUM).exists():
        pytest.skip("no /usr/bin/chromium")
    port, viser_port = free_port(), free_port()
    settings = Settings(port=port, viser_port=viser_port, data_dir=tmp_path_factory.mktemp("browser"),
                        default_scene="tjunction")
    viser_server = viser.ViserServer(host="127.0.0.1", port=viser_port, verbose=False)
    scene3d = Scene3D(viser_server)
    app = create_app(settings, scene3d=scene3d)
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started and time.monotonic() < deadline:
        time.sleep(0.05)
    yield {"console": f"http://127.0.0.1:{port}/", "viser": f"http://127.0.0.1:{viser_port}/", "scene3d": scene3d,
           "viser_server": viser_server}
    server.should_exit = True
    thread.join(10)
    viser_server.stop()


@pytest.fixture(scope="module")
def browser():
    with playwright_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def new_page(browser, console_url):
    """Pages are closed after each test: a page showing the 3D view keeps software WebGL busy. A page
    `with_3d=False` never loads the viser client (its requests are refused), for the tests that do
    not look at the 3D view: on two shared cores software WebGL is what makes a page slow."""
    pages = []
    viser_port = console_url["viser"].rstrip("/").rsplit(":", 1)[1]

    def make(width: int, height: int, with_3d: bool = True):
        page = browser.new_page(viewport={"width": width, "height": height})
        if not with_3d:
            page.route(re.compile(rf"^https?://[^/]+:{viser_port}/"), lambda route: route.abort())
        pages.append(page)
        return page

    yield make
    for page in pages:
        page.close()
