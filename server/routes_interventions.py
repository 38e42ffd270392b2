"""The operator's interventions in the flying mission, and the rules the reasoner uses.

`POST /api/missions/{id}/interventions` hands a no-go box, an "explore this region next" or a new
budget to the flying mission (it takes it before its next event; the `intervention` event on its
stream and on the feed says what it changed). `GET /api/rules` shows the rules in use in place of
rules.lp; `PUT /api/rules` changes them for the flying mission (an intervention too) and the missions
after it: clingo checks them first, and an error (422) names its line while the old rules stay.
"""

from __future__ import annotations

from fastapi import APIRouter, HTTPException

from explorer.knowledge.reasoner import RULES_PATH, RuleError
from explorer.knowledge.rule_check import check_rules_bounded

from . import schemas
from .deps import ConsoleDep, TokenDep

router = APIRouter(prefix="/api", tags=["interventions"])


@router.post("/missions/{mission_id}/interventions", response_model=schemas.InterventionOut,
             responses=schemas.error_responses(400, 401, 403, 404, 409, 413, 422))
def intervene(mission_id: str, body: schemas.InterventionIn, console: ConsoleDep,
              _: TokenDep) -> schemas.InterventionOut:
    """A no-go box (`{"action": "no_go", "min": [x, y, z], "max": [x, y, z], "name": "shaft"}`),
    `{"action": "prefer", "region": "rgn4"}` or `{"action": "budget", "budget_s": 300}`."""
    if console.records.get(mission_id) is None:
        raise HTTPException(404, f"mission: unknown mission {mission_id!r}")
    live = console.runner.live(mission_id)
    if live is None or live.done.is_set():
        raise HTTPException(409, f"mission {mission_id} is not flying: interventions are for a flying mission")
    if live.takes_interventions is False:
        raise HTTPException(409, f"mission {mission_id} takes no interventions (it is no explorer mission)")
    item = body
    details = item.model_dump(exclude={"action"})
    if isinstance(item, schemas.NoGoIn) and not item.name:
        details["name"] = f"op{sum(1 for e in live.events if e.get('kind') == 'intervention') + 1}"
    accepted = console.runner.intervene(mission_id, item.action, details)
    words = {"no_go": f"no-go box {details.get('name')}", "prefer": f"explore {details.get('region')} next",
             "budget": f"budget {details.get('budget_s')} s"}[item.action]
    message = f"{words}: handed to the mission" if accepted else f"{words}: the mission ended meanwhile"
    return schemas.InterventionOut(id=mission_id, action=item.action, accepted=accepted, message=message)


@router.get("/rules", response_model=schemas.RulesOut, responses=schemas.error_responses(400))
def rules(console: ConsoleDep) -> schemas.RulesOut:
    """The rules the next decisions use in place of rules.lp."""
    custom = console.runner.rules_text
    return schemas.RulesOut(source=custom if custom is not None else RULES_PATH.read_text(), custom=custom is not None)


@router.put("/rules", response_model=schemas.RulesOut, responses=schemas.error_responses(400, 401, 403, 413, 422))
def set_rules(body: schemas.RulesIn, console: ConsoleDep, _: TokenDep) -> schemas.RulesOut:
    """New rules in place of rules.lp, for the flying mission (before its next decision) and those
    after it. 422 with clingo's message and line when clingo refuses them; the old rules stay."""
    try:
        check_rules_bounded(body.source, source="rules")  # clingo's check, in a child with time and memory limits
    except RuleError as exc:
        raise HTTPException(422, f"rules: line {exc.line}: {exc.message}" if exc.line else f"rules: {exc.message}") \
            from None
    runner = console.runner
    runner.rules_text = body.source
    current = runner.current
    applied = None
    if current is not None and not current.done.is_set() and current.takes_interventions is not False \
            and runner.intervene(current.id, "rules", {"source": body.source}):
        applied = current.id
    console.feed.publish("rules", {"applied_to": applied})
    return schemas.RulesOut(source=body.source, custom=True, applied_to=applied)
