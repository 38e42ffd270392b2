"""The live stream of a mission's events as server-sent events (`text/event-stream`).

`GET /api/missions/{id}/events?since=N` replays events from sequence number N (or the
`Last-Event-ID` header the browser sends when it reconnects) and follows the flying mission until it
ends; for a finished mission it replays the recorded event log. Each message: `id: <seq>`,
`event: <kind>`, `data: <json>`; a final `event: close` says the stream is complete. Scans arrive
without their points (the 3D view draws those).
"""

from __future__ import annotations

import asyncio
import json
import re
import threading
from collections.abc import AsyncIterator
from pathlib import Path

from fastapi import APIRouter, HTTPException, Query, Request
from fastapi.responses import StreamingResponse

from . import schemas
from .deps import ConsoleDep
from .runner import LiveMission

router = APIRouter(prefix="/api/missions", tags=["stream"])

POLL_S = 0.1
KEEPALIVE_S = 10.0
BATCH = 500
MAX_SEQ = 2**31 - 1
_EVENT_ID = re.compile(r"[0-9]{1,10}")  # ASCII digits only: '²'.isdigit() is True, int('²') fails


def _message(item: dict) -> str:
    return f"id: {item['seq']}\nevent: {item['kind']}\ndata: {json.dumps(item, separators=(',', ':'))}\n\n"


async def _follow(live: LiveMission, since: int, request: Request, stopping: threading.Event) -> AsyncIterator[str]:
    """The live events from `since` on, until the mission ends ("close"), the client goes, or the server
    stops (`stopping`: the stream just ends, and the page's EventSource reconnects when it is back)."""
    seq = since
    idle = 0.0
    yield "retry: 2000\n\n"
    while not stopping.is_set():
        items = live.events_since(seq)[:BATCH]
        if items:
            idle = 0.0
            seq += len(items)
            yield "".join(_message(item) for item in items)
            continue
        if live.done.is_set():
            yield "event: close\ndata: {}\n\n"
            return
        if await request.is_disconnected():
            return
        await asyncio.sleep(POLL_S)
        idle += POLL_S
        if idle >= KEEPALIVE_S:
            idle = 0.0
            yield ": keep-alive\n\n"


async def _replay(path: Path, since: int) -> AsyncIterator[str]:
    yield "retry: 2000\n\n"
    if path.is_file():
        with path.open() as f:
            chunk: list[str] = []
            for n, line in enumerate(f):
                if n < since or not line.strip():
                    continue
                try:
                    item = json.loads(line)
                except ValueError:  # a line a killed server left half-written (repaired on start)
                    continue
                item.setdefault("seq", n)
                chunk.append(_message(item))
                if len(chunk) >= BATCH:
                    yield "".join(chunk)
                    chunk = []
                    await asyncio.sleep(0)
            if chunk:
                yield "".join(chunk)
    yield "event: close\ndata: {}\n\n"


@router.get("/{mission_id}/events", response_class=StreamingResponse,
            responses={200: {"content": {"text/event-stream": {"schema": {"type": "string"}}}},
                       **schemas.error_responses(400, 404, 422)})
async def mission_events(mission_id: str, request: Request, console: ConsoleDep,
                         since: int = Query(0, ge=0, le=MAX_SEQ)) -> StreamingResponse:
    last_id = (request.headers.get("last-event-id") or "").strip()
    if last_id:
        if not _EVENT_ID.fullmatch(last_id) or int(last_id) >= MAX_SEQ:
            raise HTTPException(400, f"Last-Event-ID: expected the number of an event, got {last_id[:20]!r}")
        since = int(last_id) + 1
    live = console.runner.live(mission_id)
    if live is not None:
        stream = _follow(live, since, request, console.stopping)
    else:
        record = console.records.get(mission_id)
        if record is None:
            raise HTTPException(404, f"mission: unknown mission {mission_id!r}")
        stream = _replay(console.settings.missions_dir / mission_id / "events.jsonl", since)
    return StreamingResponse(stream, media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
