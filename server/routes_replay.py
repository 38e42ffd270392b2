"""Replay: a recorded mission's timeline, the mission at a moment, and the 3D view at that moment.

`GET /api/missions/{id}/timeline` and `GET /api/missions/{id}/frame?t=` read the mission's recording
(server.replay); `PUT /api/scene3d/replay` shows it in the 3D view. A mission still flying is not
replayed (409): the 3D view and the panels follow it live. The 3D view is one for the server: a
replay shows there until a mission starts (which takes the view over) or another replay is shown.
"""

from __future__ import annotations

import asyncio

from fastapi import APIRouter, HTTPException, Query

from explorer.recording import Recording, RecordingError

from . import replay, schemas
from .deps import Console, ConsoleDep, TokenDep

router = APIRouter(prefix="/api", tags=["replay"])


def _recording(console: Console, mission_id: str) -> Recording:
    if console.records.get(mission_id) is None:
        raise HTTPException(404, f"mission: unknown mission {mission_id!r}")
    if console.runner.busy() and console.runner.live(mission_id) is not None:
        raise HTTPException(409, f"mission {mission_id} is still flying: it is replayed once it ends")
    assert console.replays is not None
    try:
        recording = console.replays.get(mission_id)
    except RecordingError as exc:
        raise HTTPException(404, f"recording: {exc}") from None
    if recording is None:
        raise HTTPException(404, f"recording: mission {mission_id} has no recording (mission.mcap)")
    return recording


@router.get("/missions/{mission_id}/timeline", response_model=schemas.TimelineOut,
            responses=schemas.error_responses(400, 404, 409))
async def mission_timeline(mission_id: str, console: ConsoleDep) -> schemas.TimelineOut:
    """The timeline of a recorded mission: duration, marks (decisions, phases, interventions, end)."""
    recording = await asyncio.to_thread(_recording, console, mission_id)
    return schemas.TimelineOut.model_validate(replay.timeline(mission_id, recording))


@router.get("/missions/{mission_id}/frame", response_model=schemas.FrameOut,
            responses=schemas.error_responses(400, 404, 409, 422))
async def mission_frame(mission_id: str, console: ConsoleDep,
                        t: float = Query(0.0, ge=0, le=7 * 86400, description="simulated seconds")) -> schemas.FrameOut:
    """The recorded mission at `t` simulated seconds (clamped to its length)."""
    recording = await asyncio.to_thread(_recording, console, mission_id)
    out, _ = replay.frame_out(mission_id, recording, t)
    return schemas.FrameOut.model_validate(out)


@router.put("/scene3d/replay", response_model=schemas.FrameOut,
            responses=schemas.error_responses(400, 401, 403, 404, 409, 413, 422))
def show_replay(body: schemas.ReplayShow, console: ConsoleDep, _: TokenDep) -> schemas.FrameOut:
    """Show a recorded mission at `time_s` in the 3D view (the map then, the drone, the paths flown and
    planned, regions, graph). 409 while a mission flies: the view is the flying mission's."""
    if console.scene3d is None:
        raise HTTPException(404, "scene3d: the 3D view is not running in this server")
    if console.runner.busy():
        current = console.runner.current
        raise HTTPException(409, f"the 3D view follows mission {current.id if current else ''}, which is flying; "
                                 "replays show there once it ends")
    recording = _recording(console, body.mission_id)
    record = console.records.get(body.mission_id)
    assert record is not None
    try:
        scene = console.catalog.load(record.scene)
    except Exception as exc:
        raise HTTPException(404, f"scene: the mission's scene {record.scene!r} cannot be loaded ({exc})") from None
    out, frame = replay.frame_out(body.mission_id, recording, body.time_s)
    console.scene3d.show_frame(body.mission_id, scene, frame, out["graph"])
    return schemas.FrameOut.model_validate(out)
