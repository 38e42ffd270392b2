"""The Bench page in headless Chromium: pick a results store, read its Table I, see its figures, and
lay two missions' coverage curves and tracks side by side. A screenshot goes to test-artifacts/."""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

import pytest
import uvicorn

from server.app import create_app
from server.settings import Settings

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "server"))
from bench_fixtures import make_store  # noqa: E402

playwright_api = pytest.importorskip("playwright.sync_api")
pytestmark = [pytest.mark.browser, pytest.mark.slow]

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"]
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"


@pytest.fixture(scope="module")
def bench_url(tmp_path_factory):
    if not Path(CHROMIUM).exists():
        pytest.skip("no /usr/bin/chromium")
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    data = tmp_path_factory.mktemp("bench-browser")
    make_store(data / "bench" / "demo")
    settings = Settings(port=port, viser_port=port + 1 if port < 65535 else port - 1, data_dir=data,
                        default_scene="tjunction")
    server = uvicorn.Server(uvicorn.Config(create_app(settings), host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started and time.monotonic() < deadline:
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}/bench.html"
    server.should_exit = True
    thread.join(10)


def test_the_bench_page_shows_a_store_and_two_missions_side_by_side(bench_url) -> None:
    expect = playwright_api.expect
    with playwright_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1500, "height": 1100})
        page.goto(bench_url)
        expect(page.locator("#store-badge")).to_have_text("demo", timeout=30_000)
        table = page.locator("#bench-table tbody tr")
        expect(table).to_have_count(3)
        expect(table.filter(has_text="frontier")).to_contain_text("corridor none")
        expect(page.locator("#missions tbody tr.failed")).to_contain_text("failed")
        expect(page.locator("#figures img")).to_have_count(3, timeout=60_000)  # Figures 7, 8, one coverage plot
        page.get_by_label("A: corridor · frontier · none · seed 0").check()
        page.get_by_label("B: corridor · nearest · none · seed 0").check()
        expect(page.locator("#compare-panel")).to_have_attribute("data-ready", "ab", timeout=20_000)
        expect(page.locator("#compare-curves path.curve-a")).to_have_count(1)
        expect(page.locator("#compare-curves path.curve-b")).to_have_count(1)
        expect(page.locator("#track-a path.path-a")).to_have_count(1)
        expect(page.locator("#track-b path.path-b")).to_have_count(1)
        expect(page.locator("#pick-b")).to_contain_text("nearest")
        page.wait_for_function("Array.from(document.images).every((img) => img.complete && img.naturalWidth > 0)")
        ARTIFACTS.mkdir(exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "bench-page.png"), full_page=True)
        browser.close()
