"""The operator's interventions in a real mission on tjunction: a no-go box the drone never flies into
and whose region the rules avoid; "explore this region next", which the next decision follows and
explains; a new budget that the battery takes; rules clingo refuses (the old rules stay) and rules it
takes. Each is an InterventionEvent."""

from __future__ import annotations

import numpy as np
import pytest

from explorer.common.events import DecisionEvent, InterventionEvent
from explorer.knowledge.reasoner import RULES_PATH
from explorer.mission import Mission, MissionConfig
from explorer.scene import load_scene

EAST_BOX = {"name": "east", "min": [4.0, -2.0, 0.0], "max": [9.5, 2.0, 3.0]}


def _mission() -> Mission:
    return Mission(load_scene("tjunction"), MissionConfig(strategy="semantic", think_time_s=0.05, seed=0))


def _reasons(decision: DecisionEvent, region: str) -> list[str]:
    regions = decision.explanation.get("regions", {})
    return list((regions.get(region) or {}).get("reasons", []))


@pytest.fixture(scope="module")
def boxed():
    """A mission with the east arm boxed off from the start, a refused rules text and a new budget
    after its first decision."""
    mission = _mission()
    mission.request_intervention("no_go", EAST_BOX)
    events, asked = [], False
    for event in mission.run():
        events.append(event)
        if isinstance(event, DecisionEvent) and not asked:
            asked = True
            mission.request_intervention("rules", {"source": "this is not clingo ("})
            mission.request_intervention("budget", {"budget_s": event.time_s + 200.0})
            mission.request_intervention("budget", {"budget_s": 0.5})  # less than flown already
    return mission, events


def test_the_drone_never_flies_into_a_no_go_box(boxed):
    mission, events = boxed
    boxes = [e for e in events if isinstance(e, InterventionEvent) and e.action == "no_go"]
    assert len(boxes) == 1 and boxes[0].applied and "no-go box east" in boxes[0].message
    radius = mission.scene.robot.radius_m
    flown = mission.trajectory[:, 1:]
    assert np.all(flown[:, 0] < EAST_BOX["min"][0] - radius + 1e-6), flown[:, 0].max()
    avoided = {rid for d in events if isinstance(d, DecisionEvent) for rid in d.explanation.get("regions", {})
               if f"rejected({rid},avoid(operator))" in _reasons(d, rid)}
    assert avoided, "no decision rejected the boxed region"
    east = [r for r in mission.world.regions.regions.values() if r.id in avoided]
    assert all(r.bbox_max[0] >= EAST_BOX["min"][0] for r in east)
    decision = next(d for d in events if isinstance(d, DecisionEvent) and avoided & set(d.explanation["regions"]))
    rid = next(iter(avoided & set(decision.explanation["regions"])))
    assert "no-go box" in decision.explanation["regions"][rid]["sentence"]


def test_refused_rules_keep_the_old_and_a_budget_sets_the_battery(boxed):
    mission, events = boxed
    rules = next(e for e in events if isinstance(e, InterventionEvent) and e.action == "rules")
    assert not rules.applied and "old rules stay" in rules.message and ":1:" in rules.message
    assert mission.reasoner.rules_text == RULES_PATH.read_text()
    budgets = [e for e in events if isinstance(e, InterventionEvent) and e.action == "budget"]
    assert [b.applied for b in budgets] == [True, False]
    assert "flown already" in budgets[1].message
    asked = budgets[0].details["budget_s"]
    assert mission.robot.drone.spec.endurance_s == pytest.approx(asked)
    assert mission.metrics().exploration_time_s <= asked


def _first_decision(mission: Mission, prefer: str | None = None) -> DecisionEvent:
    """The mission's first decision (then it is aborted); `prefer` is asked for as soon as that region
    is known, before the decision."""
    asked = prefer is None
    first = None
    for event in mission.run():
        if not asked and prefer in mission.graph.regions:
            mission.request_intervention("prefer", {"region": prefer})
            asked = True
        if isinstance(event, DecisionEvent) and first is None:
            first = event
            mission.request_abort()
    assert first is not None
    return first


def test_explore_this_region_next_is_the_next_decision():
    """The same mission twice (it is deterministic): the region the rules ranked behind the chosen one
    goes first once the operator prefers it, and the decision says so."""
    plain = _first_decision(_mission())
    beaten = [rid for rid in plain.explanation["regions"] if any(r.startswith("beaten(") for r in _reasons(plain, rid))]
    assert plain.formula == "phi2" and beaten, plain.explanation
    mission = _mission()
    preferred = _first_decision(mission, prefer=beaten[0])
    assert preferred.chosen == beaten[0] != plain.chosen
    assert f"chosen({beaten[0]},preferred(operator))" in _reasons(preferred, beaten[0])
    assert "operator asked" in preferred.explanation["regions"][beaten[0]]["sentence"]
    taken = [e for e in mission.interventions.applied if e.action == "prefer"]
    assert taken and taken[0].applied and taken[0].time_s <= preferred.time_s


def test_new_rules_are_used_by_the_next_decision():
    mission = _mission()
    extra = RULES_PATH.read_text() + "\n#program base.\navoid(R, no_entries) :- type(R, entry).\n"
    seen = None
    for event in mission.run():
        if isinstance(event, DecisionEvent):
            if seen is None:
                seen = event
                mission.request_intervention("rules", {"source": extra})
            else:
                reasons = [r for rid in event.explanation["regions"] for r in _reasons(event, rid)]
                assert any("avoid(no_entries)" in r for r in reasons), reasons
                mission.request_abort()
                break
    rules = [e for e in mission.interventions.applied if e.action == "rules"]
    assert rules and rules[0].applied and mission.reasoner.rules_text == extra


def test_an_unknown_intervention_is_refused():
    with pytest.raises(ValueError, match="unknown action 'teleport'"):
        _mission().request_intervention("teleport", {})
