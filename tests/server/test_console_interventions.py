"""Interventions through the API on a real mission (tjunction at real time): a new budget, a no-go
box, "explore next" for a region nobody knows, rules clingo refuses (422 with the line, the old rules
stay) and rules it takes; each one an `intervention` event in the stream, the recording and the
timeline's marks. And the errors: unknown mission, a mission not flying, a malformed box."""

from __future__ import annotations

import json

import pytest
from console_fixtures import make_client, scripted, wait_for, wait_until_ended  # noqa: F401

from explorer.knowledge.reasoner import RULES_PATH
from server.runner import real_mission

pytestmark = pytest.mark.slow


def _interventions(api, mission_id: str) -> list[dict]:
    events = api.get(f"/api/missions/{mission_id}/events.jsonl")
    assert events.status_code == 200, events.text
    return [e for e in map(json.loads, events.text.splitlines()) if e["kind"] == "intervention"]


def test_interventions_reach_the_real_mission_and_its_record(make_client):  # noqa: F811
    api = make_client(factory=real_mission)
    mission_id = api.post("/api/missions", json={"scene": "tjunction", "strategy": "semantic",
                                                 "preset": "unlimited", "speed": 1}).json()["id"]
    wait_for(lambda: (api.get(f"/api/missions/{mission_id}").json()["status"] or {}).get("time_s", 0) > 0.5, 300)
    url = f"/api/missions/{mission_id}/interventions"
    budget = api.post(url, json={"action": "budget", "budget_s": 400})
    assert budget.status_code == 200 and budget.json()["accepted"], budget.text
    box = api.post(url, json={"action": "no_go", "min": [4, -2, 0], "max": [9.5, 2, 3]})
    assert box.json()["accepted"] and "op" in box.json()["message"]
    assert api.post(url, json={"action": "prefer", "region": "rgn99"}).json()["accepted"]
    bad = api.put("/api/rules", json={"source": "region(R) :- \n  this is wrong ("})
    assert bad.status_code == 422 and bad.json()["detail"].startswith("rules: line 2:"), bad.text
    assert api.get("/api/rules").json() == {"source": RULES_PATH.read_text(), "custom": False, "applied_to": None}
    good = RULES_PATH.read_text() + "\n% the operator's copy\n"
    changed = api.put("/api/rules", json={"source": good})
    assert changed.status_code == 200 and changed.json()["applied_to"] == mission_id
    assert api.get("/api/rules").json()["custom"] is True
    api.post(f"/api/missions/{mission_id}/abort")
    done = wait_until_ended(api, mission_id, 300)
    assert done["state"] == "aborted"
    taken = {e["action"]: e for e in _interventions(api, mission_id)}
    assert set(taken) == {"budget", "no_go", "prefer", "rules"}, taken
    assert taken["budget"]["applied"] and taken["no_go"]["applied"] and taken["rules"]["applied"]
    assert not taken["prefer"]["applied"] and "no region rgn99" in taken["prefer"]["message"]
    timeline = api.get(f"/api/missions/{mission_id}/timeline").json()
    assert sum(m["kind"] == "intervention" for m in timeline["marks"]) == 4
    assert len(timeline["interventions"]) == 4
    assert done["metrics"]["battery_left_s"] <= 400


def test_intervention_errors_name_the_problem(make_client):  # noqa: F811
    api = make_client(factory=scripted(steps=400))
    assert api.post("/api/missions/nope/interventions", json={"action": "budget", "budget_s": 10}).status_code == 404
    mission_id = api.post("/api/missions", json={"scene": "tjunction", "strategy": "semantic",
                                                 "speed": 1}).json()["id"]
    wait_for(lambda: api.get(f"/api/missions/{mission_id}").json()["status"] is not None)
    url = f"/api/missions/{mission_id}/interventions"
    flat = api.post(url, json={"action": "no_go", "min": [0, 0, 0], "max": [1, 1, 0]})
    assert flat.status_code == 422 and "0.05 m" in flat.text
    assert api.post(url, json={"action": "teleport"}).status_code == 422
    assert api.post(url, json={"action": "budget", "budget_s": -5}).status_code == 422
    scripted_only = api.post(url, json={"action": "budget", "budget_s": 10})
    assert scripted_only.status_code == 409 and "takes no interventions" in scripted_only.json()["detail"]
    api.post(f"/api/missions/{mission_id}/abort")
    wait_until_ended(api, mission_id)
    ended = api.post(url, json={"action": "budget", "budget_s": 10})
    assert ended.status_code == 409 and "not flying" in ended.json()["detail"]


def test_rules_too_costly_to_ground_are_refused_and_the_old_rules_stay(make_client):  # noqa: F811
    """`a(1..100000000).` would hold the request for minutes and take gigabytes: it is grounded in a
    child with a time and a memory limit, and refused."""
    api = make_client()
    bad = api.put("/api/rules", json={"source": "a(1..100000000).\nb(X, Y) :- a(X), a(Y).\n"})
    assert bad.status_code == 422, bad.text
    assert "limit" in bad.json()["detail"], bad.text
    assert api.get("/api/rules").json()["source"] == RULES_PATH.read_text()
