"""The real console in headless Chromium (Playwright, /usr/bin/chromium; no browser is downloaded):
open it, load `mine`, start a real mission, watch the status and the graph change, click a
region and read why it was or was not chosen, abort. Screenshots of the console and of the 3D view
go to test-artifacts/."""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from browser_fixtures import (  # noqa: E402, F401
    ARTIFACTS,
    browser,
    console_url,
    free_port,
    new_page,
    playwright_api,
)

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def test_the_3d_view_renders(console_url, new_page):  # noqa: F811
    """First, while the scene is still light: the viser client loads with the console's panel folded
    (the view is the drone's), which opens on a click to the layers and the follow-the-drone switch."""
    expect = playwright_api.expect
    page = new_page(1200, 760)
    page.goto(console_url["viser"])
    expand = page.get_by_role("button", name="Expand panel")
    expect(expand).to_be_visible(timeout=60_000)
    expect(page.get_by_text("Layers")).to_be_hidden()
    expand.click()
    expect(page.get_by_text("Layers")).to_be_visible(timeout=30_000)
    expect(page.get_by_text("Follow the drone")).to_be_visible()
    expect(page.get_by_text(re.compile("Fused point cloud"))).to_be_hidden()  # the folder is folded too
    page.get_by_text("Layers").click()
    expect(page.get_by_text(re.compile("Fused point cloud"))).to_be_visible(timeout=30_000)
    page.wait_for_timeout(1500)
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "viser-3d-view.png"), timeout=90_000)


def test_console_start_watch_inspect_abort(console_url, new_page):  # noqa: F811
    ARTIFACTS.mkdir(exist_ok=True)
    page = new_page(1500, 950)
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(console_url["console"])
    expect = playwright_api.expect
    expect(page.locator("#server-badge")).to_have_text("online", timeout=20_000)
    page.select_option("#scene-select", "mine")  # a mission of minutes at 1x: still flying when Abort is clicked
    expect(page.locator("#scene-facts")).to_contain_text("reachable free", timeout=30_000)
    expect(page.locator("#scene-preview")).to_be_visible(timeout=30_000)

    expect(page.locator("#strategy")).to_have_value("tour")  # the default strategy
    page.select_option("#strategy", "semantic")
    page.select_option("#speed", "1")  # real time: slow enough to watch and click
    page.click("#start")
    expect(page.locator("#mission-badge")).to_contain_text("flying", timeout=20_000)
    expect(page.locator("#abort")).to_be_enabled()

    # in a fresh clone the mission's server compiles numba's kernels first (a minute and more on a busy
    # 2-core machine); after that the clock moves within a second
    first_time = _wait_for_text(page, "#st-time", lambda t: t not in ("–", "0:00"), timeout_s=240.0)
    _wait_for_text(page, "#st-time", lambda t: t != first_time)  # the simulated clock moves on
    expect(page.locator("#st-phase")).not_to_have_text("–")
    expect(page.locator("#graph-map [data-region]").first).to_be_visible(timeout=60_000)
    regions_before = page.locator("#graph-map [data-region]").count()
    expect(page.locator("#decision .formula")).to_be_visible(timeout=90_000)  # the reasoner has decided
    assert page.locator("#graph-map [data-region]").count() >= regions_before >= 1

    node = page.locator("#graph-map [data-region]").first
    region_id = node.get_attribute("data-region")
    node.click()
    detail = page.locator("#region-detail")
    expect(detail).to_contain_text(region_id)
    expect(detail).to_contain_text("exp")
    expect(detail.locator(".why")).not_to_be_empty()  # the explanation sentence or "says nothing"
    page.wait_for_timeout(1500)
    page.screenshot(path=str(ARTIFACTS / "console-during-mission.png"), timeout=90_000)
    page.locator("#viser").screenshot(path=str(ARTIFACTS / "console-3d-iframe.png"), timeout=90_000)

    page.click("#abort")
    expect(page.locator("#st-phase")).to_have_text("aborted", timeout=30_000)
    expect(page.locator("#mission-badge")).to_contain_text("no mission")
    expect(page.locator("#history tbody tr").first).to_contain_text("aborted", timeout=10_000)
    expect(page.locator("#report")).to_contain_text("aborted")
    expect(page.locator("#start")).to_be_enabled()
    page.screenshot(path=str(ARTIFACTS / "console-after-abort.png"), timeout=90_000)
    assert not errors, errors


def test_console_shows_api_errors_clearly(console_url, new_page):  # noqa: F811
    page = new_page(1400, 900)
    page.goto(console_url["console"])
    playwright_api.expect(page.locator("#server-badge")).to_have_text("online", timeout=20_000)
    page.set_input_files("#scene-upload", files=[
        {"name": "scene.yaml", "mimeType": "application/x-yaml", "buffer": b"name: [unclosed\n  start: 1"}])
    toast = page.locator(".toast.error").first
    playwright_api.expect(toast).to_contain_text("not valid YAML", timeout=20_000)


def test_a_mission_started_elsewhere_brings_its_scene_into_the_panel(console_url, new_page):  # noqa: F811
    """Two pages open before a mission is started through the API, on another scene than the selected
    one: without a reload both follow it (the live feed), the Scene panel turns to that scene (its facts
    and endurance belong to the mission) and the Mission form to its strategy and budget, the history
    shows it flying and then how it ended."""
    expect = playwright_api.expect
    pages = [new_page(1400, 900, with_3d=False) for _ in range(2)]
    for page in pages:
        page.goto(console_url["console"])
        expect(page.locator("#server-badge")).to_have_text("online", timeout=30_000)
        expect(page.locator("#scene-select")).to_have_value("tjunction", timeout=30_000)
    created = pages[0].request.post(f"{console_url['console']}api/missions",
                                    data={"scene": "corridor", "strategy": "nearest", "budget_s": 20})
    assert created.ok, created.text()
    mission_id = created.json()["id"]
    for page in pages:
        expect(page.locator("#mission-id")).to_have_text(mission_id, timeout=30_000)
        expect(page.locator("#scene-select")).to_have_value("corridor", timeout=30_000)
        expect(page.locator("#strategy")).to_have_value("nearest", timeout=30_000)  # the form would fly it again
        expect(page.locator("#preset")).to_have_value("__custom", timeout=30_000)
        expect(page.locator("#budget")).to_have_value("20", timeout=30_000)
        expect(page.locator(f"#history tbody tr[data-id='{mission_id}']")).to_have_count(1, timeout=30_000)
    for page in pages:
        expect(page.locator("#mission-badge")).to_contain_text("no mission", timeout=120_000)  # it ends
        row = page.locator(f"#history tbody tr[data-id='{mission_id}']")
        expect(row).not_to_contain_text("running", timeout=30_000)
        expect(page.locator("#scene-facts")).to_contain_text("reachable free", timeout=60_000)
    states = [page.locator(f"#history tbody tr[data-id='{mission_id}'] .state").inner_text() for page in pages]
    assert states[0] == states[1] and states[0] in ("finished", "aborted"), states
    record = pages[0].request.get(f"{console_url['console']}api/missions/{mission_id}").json()
    final = f"{100 * record['metrics']['coverage']:.1f} %"
    for page in pages:  # both pages end on the mission's own final coverage
        expect(page.locator("#st-coverage")).to_have_text(final, timeout=30_000)


def _wait_for_text(page, selector: str, ok, timeout_s: float = 60.0) -> str:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        text = page.locator(selector).inner_text()
        if ok(text):
            return text
        page.wait_for_timeout(200)
    raise AssertionError(f"{selector} never satisfied the condition (last: {text!r})")


def test_the_page_survives_a_server_restart(new_page, tmp_path):  # noqa: F811
    """`explorer serve` stops and comes back: the page says so, then reloads on its own."""
    import subprocess
    import sys

    port, viser_port = free_port(), free_port()
    cmd = [sys.executable, "-m", "explorer.cli", "serve", "--port", str(port), "--viser-port", str(viser_port),
           "--scene", "tjunction", "--data-dir", str(tmp_path / "data")]
    server = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        page = new_page(1400, 900)
        expect = playwright_api.expect
        _goto_when_up(page, f"http://127.0.0.1:{port}/")
        expect(page.locator("#server-badge")).to_have_text("online", timeout=30_000)
        server.terminate()
        server.wait(30)
        expect(page.locator("#banner")).to_contain_text("cannot be reached", timeout=15_000)
        expect(page.locator("#server-badge")).to_have_text("offline")
        server = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        expect(page.locator("#server-badge")).to_have_text("online", timeout=60_000)
        expect(page.locator("#banner")).to_be_hidden()
        expect(page.locator("#scene-select option[value=tjunction]")).to_have_count(1)
    finally:
        server.terminate()
        server.wait(30)


def _goto_when_up(page, url: str, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            page.goto(url)
            return
        except playwright_api.Error:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.5)
