"""/api/missions: start one, list them, follow the flying one, abort/recall, and the results
(semantic graph, map, report, downloads). Live values come from the runner's snapshot, finished
ones from the records."""

from __future__ import annotations

import re
import time
import uuid
from typing import Any, Literal

from fastapi import APIRouter, HTTPException, Query
from fastapi.responses import FileResponse
from starlette.convertors import Convertor, register_url_convertor

from explorer.errors import SceneError, UnknownNameError, UserError
from explorer.mission.config import STRATEGIES, MissionConfig

from . import conversions, schemas
from .deps import Console, ConsoleDep, TokenDep
from .records import MissionRecord
from .runner import MissionBusy, MissionRequest, mission_summary

router = APIRouter(prefix="/api/missions", tags=["missions"])

DOWNLOADS = {
    "map.ply": "application/octet-stream", "graph.graphml": "application/xml",
    "graph.json": "application/json", "graph.lp": "text/plain", "trajectory.csv": "text/csv",
    "events.jsonl": "application/x-ndjson", "metrics.json": "application/json",
    "mission.mcap": "application/octet-stream",
}


def _record(console: Console, mission_id: str) -> MissionRecord:
    record = console.records.get(mission_id)
    if record is None:
        raise HTTPException(404, f"mission: unknown mission {mission_id!r}")
    return record


def _detail(console: Console, record: MissionRecord) -> schemas.MissionDetail:
    live = console.runner.live(record.id)
    base = mission_summary(record, live)
    if live is not None:
        status, decision = live.status, live.last_decision
        curve, count = live.coverage_curve, len(live.events)
    else:
        status, decision, curve, count = (record.status, record.last_decision, record.coverage_curve,
                                          record.event_count)
    folder = console.settings.missions_dir / record.id
    downloads = {name: f"/api/missions/{record.id}/{name}" for name in DOWNLOADS if (folder / name).is_file()}
    if base["state"] != "running" and (folder / "map.ply").is_file():
        downloads["report"] = f"/api/missions/{record.id}/report"
    return schemas.MissionDetail.model_validate({
        **base, "status": status, "last_decision": decision, "coverage_curve": list(curve), "event_count": count,
        "downloads": downloads if base["state"] != "running" else {}})


def _config(console: Console, body: schemas.MissionCreate) -> tuple[Any, MissionConfig]:
    try:
        scene = console.catalog.load(body.scene)
    except UnknownNameError as exc:
        raise HTTPException(422, f"scene: {exc}") from None
    except SceneError as exc:
        raise HTTPException(422, f"scene: {exc}") from None
    if body.strategy not in STRATEGIES:
        raise HTTPException(422, f"strategy: unknown strategy {body.strategy!r}; expected one of: "
                                 f"{', '.join(STRATEGIES)}")
    try:
        budget_s = scene.budget_for(body.preset, body.budget_s)  # a budget given wins over the preset's
    except UnknownNameError as exc:
        raise HTTPException(422, f"preset: {exc}") from None
    try:
        return scene, MissionConfig(strategy=body.strategy, budget_s=budget_s, seed=body.seed)
    except UserError as exc:
        raise HTTPException(422, str(exc)) from None


@router.post("", response_model=schemas.MissionCreated, status_code=201,
             responses=schemas.error_responses(400, 401, 403, 409, 413, 422))
def start_mission(body: schemas.MissionCreate, console: ConsoleDep, _: TokenDep) -> schemas.MissionCreated:
    current = console.runner.current
    if console.runner.busy() and current is not None:
        raise HTTPException(409, f"mission {current.id} is still flying: only one mission runs at a time; "
                                 "abort or recall it, or wait for it to end")
    scene, config = _config(console, body)
    mission_id = time.strftime("%Y%m%d-%H%M%S") + "-" + uuid.uuid4().hex[:4]
    try:
        console.runner.start(MissionRequest(mission_id=mission_id, scene_name=body.scene, scene=scene,
                                            config=config, preset=body.preset, speed=body.speed or None))
    except MissionBusy as exc:
        raise HTTPException(409, f"{exc}: only one mission runs at a time") from None
    return schemas.MissionCreated(id=mission_id, state="running",
                                  events_url=f"/api/missions/{mission_id}/events")


@router.get("", response_model=list[schemas.MissionSummary], responses=schemas.error_responses(400, 422))
def list_missions(console: ConsoleDep, limit: int = Query(50, ge=1, le=500)) -> list[schemas.MissionSummary]:
    records = console.records.list(limit)
    return [schemas.MissionSummary(**mission_summary(r, console.runner.live(r.id))) for r in records]


# The two routes the console polls while a mission flies are async: no thread hand-off, so they
# answer quickly even while the runner thread is busy (they only read snapshots and one SQLite row).
@router.get("/{mission_id}", response_model=schemas.MissionDetail, responses=schemas.error_responses(400, 404))
async def mission_detail(mission_id: str, console: ConsoleDep) -> schemas.MissionDetail:
    return _detail(console, _record(console, mission_id))


def _control(console: Console, mission_id: str, action: str) -> schemas.ControlOut:
    record = _record(console, mission_id)
    accepted = (console.runner.abort if action == "abort" else console.runner.recall)(mission_id)
    live = console.runner.live(mission_id)
    state = "running" if accepted else mission_summary(record, live)["state"]
    if accepted:
        message = "abort requested: the drone stops now" if action == "abort" else \
            "recall requested: the drone flies home now"
    else:
        message = f"mission {mission_id} is not flying ({state}); nothing to {action}"
    return schemas.ControlOut.model_validate({"id": mission_id, "action": action, "accepted": accepted,
                                              "state": state, "message": message})


@router.post("/{mission_id}/abort", response_model=schemas.ControlOut,
             responses=schemas.error_responses(400, 401, 403, 404, 413))
def abort_mission(mission_id: str, console: ConsoleDep, _: TokenDep) -> schemas.ControlOut:
    return _control(console, mission_id, "abort")


@router.post("/{mission_id}/recall", response_model=schemas.ControlOut,
             responses=schemas.error_responses(400, 401, 403, 404, 413))
def recall_mission(mission_id: str, console: ConsoleDep, _: TokenDep) -> schemas.ControlOut:
    return _control(console, mission_id, "recall")


@router.get("/{mission_id}/graph", response_model=schemas.GraphOut, responses=schemas.error_responses(400, 404))
async def mission_graph(mission_id: str, console: ConsoleDep) -> schemas.GraphOut:
    record = _record(console, mission_id)
    live = console.runner.live(mission_id)
    view = live.graph_view if live is not None else record.graph_view
    if view is None:
        view = {"nodes": [], "edges": [], "robot_region": None, "decision": None, "time_s": 0.0}
    return schemas.GraphOut(mission_id=mission_id, **view)


@router.get("/{mission_id}/report", response_model=schemas.ReportOut, responses=schemas.error_responses(400, 404))
def mission_report(mission_id: str, console: ConsoleDep) -> schemas.ReportOut:
    record = _record(console, mission_id)
    live = console.runner.live(mission_id)
    summary = mission_summary(record, live)
    curve = live.coverage_curve if live is not None else record.coverage_curve
    metrics = summary["metrics"] or {}
    return schemas.ReportOut(mission_id=mission_id, scene=record.scene, strategy=record.strategy,
                             state=summary["state"], end_reason=summary["end_reason"],
                             table_row=conversions.table_row(metrics), metrics=metrics,
                             coverage_curve=list(curve))


DownloadFile = Literal[tuple(DOWNLOADS)]  # type: ignore[valid-type]


class DownloadName(Convertor):
    """The `{filename:download}` path segment: one of DOWNLOADS. A route that took any name would also
    answer GET /api/missions/ID/abort, and its Allow header would claim a GET that is not there."""

    regex = "|".join(re.escape(name) for name in DOWNLOADS)

    def convert(self, value: str) -> str:
        return value

    def to_string(self, value: str) -> str:
        return value


register_url_convertor("download", DownloadName())


def unknown_file_detail(path: str) -> str | None:
    """The 404 detail of GET /api/missions/ID/NAME for a NAME that is no download (no route takes it)."""
    if not path.startswith(router.prefix + "/"):
        return None
    parts = path.removeprefix(router.prefix).strip("/").split("/")
    routes = ("abort", "recall", "graph", "report", "events", "timeline", "frame", "interventions")
    if len(parts) != 2 or parts[1] in DOWNLOADS or parts[1] in routes:
        return None
    return f"file: no {parts[1]!r} for a mission; expected one of: {', '.join(DOWNLOADS)}"


@router.get("/{mission_id}/{filename:download}", response_class=FileResponse,
            responses={200: {"content": {media: {"schema": {"type": "string", "format": "binary"}}
                                         for media in sorted(set(DOWNLOADS.values()))}},
                       **schemas.error_responses(400, 404, 409)})
def mission_file(mission_id: str, filename: DownloadFile, console: ConsoleDep) -> FileResponse:  # type: ignore[valid-type]
    record = _record(console, mission_id)
    if console.runner.busy() and console.runner.live(mission_id) is not None:
        raise HTTPException(409, f"{filename}: written when mission {mission_id} ends")
    path = console.settings.missions_dir / record.id / filename
    if not path.is_file():
        why = f" ({record.error})" if record.error else ""
        raise HTTPException(404, f"{filename}: not available for mission {mission_id}{why}")
    return FileResponse(path, media_type=DOWNLOADS[filename], filename=f"{mission_id}-{filename}")
