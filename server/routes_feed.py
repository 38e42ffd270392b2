"""GET /api/feed: the server-wide live feed (server.feed) as server-sent events (sse-starlette).

The stream opens with a `hello` event (the feed's sequence number, whether a mission flies and its
summary) so that a page knows where things stand without a second request; then every notice as
`id: boot:seq`, `event: kind`, `data: json`. A page that reconnects sends `Last-Event-ID` and gets
what it missed; when the feed no longer holds that (or the id is of another run of the server), it
gets a fresh `hello` and reloads over REST. The stream ends when the server stops.
"""

from __future__ import annotations

import asyncio
import json
import re
from collections.abc import AsyncIterator
from typing import Any

from fastapi import APIRouter, HTTPException, Request
from sse_starlette import EventSourceResponse, ServerSentEvent

from . import schemas
from .deps import Console, ConsoleDep
from .runner import mission_summary

router = APIRouter(prefix="/api", tags=["feed"])

POLL_S = 0.15
PING_S = 10
_EVENT_ID = re.compile(r"([0-9a-f]{8}):([0-9]{1,12})")


def hello(console: Console) -> dict[str, Any]:
    """Where things stand now: the feed's last sequence number and the flying mission, if any."""
    runner = console.runner
    current = runner.current
    summary = None
    if current is not None:
        record = console.records.get(current.id)
        if record is not None:
            summary = mission_summary(record, runner.live(current.id))
    return {"seq": console.feed.last_seq, "mission_running": runner.busy(),
            "current_mission": current.id if current else None, "mission": summary}


async def _stream(console: Console, request: Request, since: int | None) -> AsyncIterator[ServerSentEvent]:
    feed = console.feed

    def event_id(seq: int) -> str:
        return f"{feed.boot}:{seq}"

    if since is None or since > feed.last_seq:  # a new page, or an id of another run of the server
        start = hello(console)
        since = start["seq"]
        yield ServerSentEvent(json.dumps(start), event="hello", id=event_id(since), retry=2000)
    while not console.stopping.is_set():
        notices, lost = feed.since(since)
        if lost:
            start = hello(console)
            since = start["seq"]
            yield ServerSentEvent(json.dumps(start), event="hello", id=event_id(since))
            continue
        for notice in notices:
            since = notice.seq
            yield ServerSentEvent(json.dumps(notice.data, separators=(",", ":")), event=notice.kind,
                                  id=event_id(notice.seq))
        if not notices:
            if await request.is_disconnected():
                return
            await asyncio.sleep(POLL_S)


@router.get("/feed", response_class=EventSourceResponse,
            responses={200: {"content": {"text/event-stream": {"schema": {"type": "string"}}}},
                       **schemas.error_responses(400)})
async def feed(request: Request, console: ConsoleDep) -> EventSourceResponse:
    """Every page's live feed: missions starting, progressing and ending wherever they were started."""
    last_id = (request.headers.get("last-event-id") or "").strip()
    since = None
    if last_id:
        match = _EVENT_ID.fullmatch(last_id)
        if match is None:
            raise HTTPException(400, f"Last-Event-ID: expected the id of a feed notice, got {last_id[:30]!r}")
        if match.group(1) == console.feed.boot:  # else the server restarted since: start afresh
            since = int(match.group(2))
    return EventSourceResponse(_stream(console, request, since), ping=PING_S,
                               headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
