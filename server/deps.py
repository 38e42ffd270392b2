"""The console's parts as one object on the app, and the `Annotated` dependency aliases the routers
use to reach them (and to check the token on mutating endpoints)."""

from __future__ import annotations

import secrets
import threading
from dataclasses import dataclass, field
from typing import Annotated, Any

from fastapi import Depends, HTTPException, Request

from .feed import Feed
from .records import Records
from .replay import ReplayCache
from .runner import MissionRunner
from .scene_catalog import SceneCatalog
from .settings import Settings


@dataclass
class Console:
    settings: Settings
    records: Records
    catalog: SceneCatalog
    runner: MissionRunner
    scene3d: Any | None = None  # server.scene3d.Scene3D when the 3D view runs
    feed: Feed = field(default_factory=Feed)  # the server-wide live feed every page follows
    replays: ReplayCache | None = None  # recordings read for replay (set by create_app)
    # set when the server is asked to stop: live event streams end, so shutdown does not wait on them
    stopping: threading.Event = field(default_factory=threading.Event)


def get_console(request: Request) -> Console:
    return request.app.state.console


ConsoleDep = Annotated[Console, Depends(get_console)]


def require_token(request: Request, console: ConsoleDep) -> None:
    """Mutating endpoints: when the server is reachable off loopback the token must come with the
    request, as `Authorization: Bearer <token>` or `X-Explorer-Token: <token>`."""
    expected = console.settings.token
    if expected is None:
        return
    given = [request.headers.get("x-explorer-token") or ""]
    auth = request.headers.get("authorization", "")
    if auth.lower().startswith("bearer "):
        given.append(auth[7:].strip())
    # either header may carry it (the schema offers both): one right token is enough
    if not any(token and secrets.compare_digest(token.encode(), expected.encode()) for token in given):
        raise HTTPException(401, "token: this server requires the token printed when it started "
                                 "(send it as 'Authorization: Bearer <token>')")


TokenDep = Annotated[None, Depends(require_token)]
