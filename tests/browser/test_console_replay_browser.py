"""Replay and the roomier 3D view in headless Chromium: a finished mission opened by a deep link,
played, paused, scrubbed and jumped to its marks, the panels at the moment shown; the 3D view at full
size and its camera following the drone; every panel readable at 1366x768. Waits poll on the page's
state with generous timeouts (two shared cores), never a fixed sleep."""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from browser_fixtures import ARTIFACTS, browser, console_url, new_page, playwright_api  # noqa: E402, F401

pytestmark = [pytest.mark.browser, pytest.mark.slow]
expect = playwright_api.expect


@pytest.fixture(scope="module")
def recorded(console_url, browser):  # noqa: F811
    """A real semantic mission on tjunction flown as fast as possible through the API, and its timeline."""
    page = browser.new_page()
    api = page.request
    base = console_url["console"]
    deadline = time.monotonic() + 300
    while api.get(f"{base}api/health").json()["mission_running"]:  # another test's mission ends first
        assert time.monotonic() < deadline, "a mission still flies"
        time.sleep(0.2)
    created = api.post(f"{base}api/missions", data={"scene": "tjunction", "strategy": "semantic",
                                                    "preset": "unlimited", "speed": 0})
    assert created.ok, created.text()
    mission_id = created.json()["id"]
    while api.get(f"{base}api/missions/{mission_id}").json()["state"] == "running":
        assert time.monotonic() < deadline, "the mission never ended"
        time.sleep(0.2)
    timeline = api.get(f"{base}api/missions/{mission_id}/timeline")
    assert timeline.ok, timeline.text()
    body = timeline.json()
    page.close()
    return {"id": mission_id, "timeline": body}


def _t(page) -> float:
    return float(page.locator("#timeline").get_attribute("data-t") or "nan")


def _wait(predicate, what: str, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"{what}: not in {timeout_s} s")
        time.sleep(0.1)


def _frame(page, console_url, mission_id, t):  # noqa: F811
    return page.request.get(f"{console_url['console']}api/missions/{mission_id}/frame?t={t}").json()


def test_a_deep_link_opens_a_replay_that_plays_pauses_scrubs_and_jumps(console_url, new_page, recorded):  # noqa: F811
    mission_id, timeline = recorded["id"], recorded["timeline"]
    duration = timeline["duration_s"]
    page = new_page(1366, 768, with_3d=False)
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(f"{console_url['console']}#mission={mission_id}&t=3")
    bar = page.locator("#timeline")
    expect(bar).to_have_class("timeline engaged", timeout=60_000)
    expect(page.locator("#tl-time")).to_contain_text("0:03 /", timeout=30_000)
    expect(page.locator("#st-time")).to_have_text("0:03", timeout=30_000)  # the panels show that moment
    counts = page.locator("#tl-marks .mark").evaluate_all("ms => ms.map(m => Number(m.dataset.count))")
    assert sum(counts) == len(timeline["marks"])  # marks at one moment share a tick
    assert page.locator("#tl-marks .mark.end").count() == 1
    at3 = _frame(page, console_url, mission_id, 3)
    if at3["last_decision"]:
        expect(page.locator("#decision .formula")).to_have_text(at3["last_decision"]["formula"], timeout=30_000)
    expect(page.locator("#graph-map [data-region]")).to_have_count(len(at3["graph"]["nodes"]), timeout=30_000)
    expect(page.locator("#coverage-chart .cursor")).to_have_count(1)

    page.select_option("#tl-speed", "5")
    page.click("#tl-play")
    expect(page.locator("#tl-play")).to_have_attribute("title", "pause")
    _wait(lambda: _t(page) > 4.0, "playback moves the clock on")
    page.click("#tl-play")  # pause
    expect(page.locator("#tl-play")).to_have_attribute("title", "play")
    paused = _t(page)
    expect(page).to_have_url(re.compile(rf"#mission={mission_id}&t=\d+$"), timeout=10_000)  # the deep link
    assert abs(int(page.url.rsplit("t=", 1)[1]) - paused) <= 0.6
    assert _t(page) == paused  # paused stays put

    target = round(duration * 0.75, 1)
    page.locator("#tl-scrub").fill(str(target))  # a scrub: the range's input event
    _wait(lambda: abs(_t(page) - target) < 0.11, "the scrub sets the moment")
    minutes, seconds = divmod(int(target), 60)
    expect(page.locator("#st-time")).to_have_text(f"{minutes}:{seconds:02d}", timeout=30_000)

    decision = next(m for m in timeline["marks"] if m["kind"] == "decision")
    page.locator(f"#tl-marks .mark[data-t='{decision['time_s']}']").click()
    _wait(lambda: abs(_t(page) - decision["time_s"]) < 0.11, "a mark jumps to its moment")
    at_mark = _frame(page, console_url, mission_id, decision["time_s"])
    expect(page.locator("#decision .formula")).to_have_text(at_mark["last_decision"]["formula"], timeout=30_000)
    expect(page.locator("#decision")).to_contain_text(at_mark["last_decision"]["chosen"] or "no region")

    page.click("#tl-leave")  # back to the mission's end
    expect(bar).to_have_class("timeline", timeout=10_000)
    expect(page.locator("#st-phase")).to_have_text("finished", timeout=30_000)
    assert "mission=" not in page.url
    assert not errors, errors


def test_a_finished_mission_in_the_history_gets_its_timeline(console_url, new_page, recorded):  # noqa: F811
    page = new_page(1366, 768, with_3d=False)
    page.goto(console_url["console"])
    row = page.locator(f"#history tbody tr[data-id='{recorded['id']}']")
    expect(row).to_have_count(1, timeout=60_000)
    row.click()
    bar = page.locator("#timeline")
    expect(bar).to_be_visible(timeout=60_000)
    expect(bar).to_have_class("timeline")  # at its end, the panels still show how it ended
    expect(page.locator("#tl-time")).to_contain_text(" / ")
    page.locator("#tl-marks .mark").first.click()
    expect(bar).to_have_class("timeline engaged", timeout=30_000)


def test_full_size_and_the_camera_following_the_drone(console_url, new_page, recorded):  # noqa: F811
    """The 3D view grows over the columns and back (Esc); with Follow drone every viewer's camera
    looks at the drone of the moment replayed."""
    mission_id, timeline = recorded["id"], recorded["timeline"]
    page = new_page(1366, 768)
    page.goto(f"{console_url['console']}#mission={mission_id}&t=2")
    expect(page.locator("#timeline")).to_have_class("timeline engaged", timeout=60_000)
    page.click("#fullsize")
    expect(page.locator("#fullsize")).to_have_attribute("aria-pressed", "true")
    expect(page.locator("#history-panel")).to_be_hidden()
    box = page.locator("#viser").bounding_box()
    assert box["width"] > 0.9 * 1366 and box["height"] > 0.6 * 768, box
    expect(page.locator("#timeline")).to_be_visible()  # the timeline stays under the view
    page.click("#follow")
    expect(page.locator("#follow")).to_have_attribute("aria-pressed", "true", timeout=30_000)
    assert page.request.get(f"{console_url['console']}api/scene3d/camera").json() == {"follow": True}
    viser_server, scene3d = console_url["viser_server"], console_url["scene3d"]
    _wait(lambda: len(viser_server.get_clients()) >= 1, "the page's viser client connects", 90)
    for t in (timeline["duration_s"] / 3, timeline["duration_s"] * 2 / 3):
        page.locator("#tl-scrub").fill(f"{t:.1f}")
        drone = _frame(page, console_url, mission_id, round(t, 1))["status"]["position"]

        def looks_at_drone(drone=drone) -> bool:
            cams = [np.asarray(c.camera.look_at, float) for c in viser_server.get_clients().values()]
            return bool(cams) and all(np.linalg.norm(c - drone) < 0.05 for c in cams)

        _wait(looks_at_drone, f"the camera looks at the drone at t={t:.1f}", 60)
    assert np.allclose(scene3d._handles["drone"].position, drone, atol=1e-3)
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "console-3d-full-size.png"), timeout=90_000)
    page.click("#follow")
    expect(page.locator("#follow")).to_have_attribute("aria-pressed", "false", timeout=30_000)
    page.keyboard.press("Escape")
    expect(page.locator("#fullsize")).to_have_attribute("aria-pressed", "false")
    expect(page.locator("#history-panel")).to_be_visible()
    page.screenshot(path=str(ARTIFACTS / "console-replay.png"), timeout=90_000)


def test_every_panel_is_readable_at_1366x768(console_url, new_page, recorded):  # noqa: F811
    page = new_page(1366, 768, with_3d=False)
    page.goto(f"{console_url['console']}#mission={recorded['id']}&t=4")
    expect(page.locator("#timeline")).to_have_class("timeline engaged", timeout=60_000)
    expect(page.locator("#decision")).not_to_have_class("decision muted", timeout=30_000)
    assert page.evaluate("document.documentElement.scrollWidth") <= 1366  # nothing runs off to the side
    for selector, min_w, min_h in (("#viser", 420, 200), ("#graph-map", 250, 140), ("#coverage-chart", 200, 140),
                                   ("#status-panel", 250, 100), ("#decision-panel", 250, 60),
                                   ("#mission-panel", 230, 150), ("#timeline", 420, 24), ("#history-panel", 230, 60)):
        box = page.locator(selector).bounding_box()
        assert box is not None, selector
        assert box["width"] >= min_w and box["height"] >= min_h, (selector, box)
        assert box["x"] >= 0 and box["x"] + box["width"] <= 1366 and box["y"] + box["height"] <= 768, (selector, box)
    for selector in ("#st-time", "#st-coverage", "#decision .formula", "#tl-time", "#start"):
        size = page.locator(selector).evaluate("e => parseFloat(getComputedStyle(e).fontSize)")
        assert size >= 11, (selector, size)
