"""The operator's interventions from the page, on a real mission: a no-go box dragged on the graph's
floor plan, a new budget, "explore next" on a region, and rules that clingo refuses (the error names
its line, which the editor selects; the old rules stay). They show on the floor plan, as messages
and as marks on the finished mission's timeline. Waits poll on the page's state (two shared cores)."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from browser_fixtures import ARTIFACTS, browser, console_url, new_page, playwright_api  # noqa: E402, F401

pytestmark = [pytest.mark.browser, pytest.mark.slow]
expect = playwright_api.expect


def test_interventions_from_the_page(console_url, new_page):  # noqa: F811
    base = console_url["console"]
    page = new_page(1366, 768, with_3d=False)
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.goto(base)
    expect(page.locator("#server-badge")).to_have_text("online", timeout=30_000)
    created = page.request.post(f"{base}api/missions", data={"scene": "tjunction", "strategy": "semantic",
                                                             "preset": "unlimited", "speed": 0.5})
    assert created.ok, created.text()
    mission_id = created.json()["id"]
    expect(page.locator("#op-nogo")).to_be_enabled(timeout=240_000)
    expect(page.locator("#graph-map [data-region]").first).to_be_visible(timeout=240_000)

    page.click("#op-nogo")
    expect(page.locator("#nogo-dialog")).to_be_visible()
    page.click("#nogo-draw")
    expect(page.locator("#graph-map")).to_have_class("graph-map drawing")
    box = page.locator("#graph-map").bounding_box()
    page.mouse.move(box["x"] + box["width"] * 0.82, box["y"] + box["height"] * 0.35)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] * 0.95, box["y"] + box["height"] * 0.6, steps=4)
    page.mouse.up()
    expect(page.locator("#nogo-dialog")).to_be_visible()
    lo_x, hi_x = float(page.input_value("#nogo-min-x")), float(page.input_value("#nogo-max-x"))
    assert lo_x < hi_x
    page.click("#nogo-send")
    expect(page.locator(".toast", has_text="operator: no-go box").first).to_contain_text("no flight into it",
                                                                                       timeout=60_000)
    expect(page.locator("#graph-map .zone")).to_have_count(1, timeout=60_000)  # taken by the mission

    page.click("#op-budget")
    page.fill("#budget-value", "500")
    page.click("#budget-send")
    expect(page.locator(".toast", has_text="budget 500 s").first).to_be_visible(timeout=60_000)

    open_region = page.locator("#graph-map [data-region]").evaluate_all(
        "ns => ns.filter(n => !n.querySelector('title').textContent.includes('(explored)')).map(n => n.dataset.region)")
    assert open_region, "every region is explored already"
    page.locator(f"#graph-map [data-region='{open_region[-1]}']").click()
    expect(page.locator("#op-prefer")).to_be_visible(timeout=30_000)
    page.click("#op-prefer")
    expect(page.locator(".toast", has_text="next").first).to_be_visible(timeout=60_000)

    page.click("#op-rules")
    expect(page.locator("#rules-text")).to_have_value(re.compile("phi1"), timeout=30_000)
    page.locator("#rules-text").fill("a(1).\nb(X) :- a(X.\n")
    page.click("#rules-send")
    expect(page.locator("#rules-error")).to_contain_text("line 2", timeout=30_000)
    expect(page.locator("#rules-text")).to_have_attribute("data-error-line", "2")
    page.screenshot(path=str(ARTIFACTS / "console-rules-error.png"), timeout=90_000)
    page.locator("#rules-dialog button[value=cancel]").click()
    assert page.request.get(f"{base}api/rules").json()["custom"] is False  # the old rules stay

    page.click("#abort")
    expect(page.locator("#st-phase")).to_have_text("aborted", timeout=120_000)
    expect(page.locator("#timeline")).to_be_visible(timeout=60_000)
    expect(page.locator("#tl-marks .mark.intervention").first).to_be_attached(timeout=30_000)
    marks = page.request.get(f"{base}api/missions/{mission_id}/timeline").json()["marks"]
    assert sum(m["kind"] == "intervention" for m in marks) == 3  # the box, the budget, the preference
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "console-interventions.png"), timeout=90_000)
    assert not errors, errors
