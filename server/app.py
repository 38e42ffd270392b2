"""The FastAPI app factory: REST API under /api, the browser console (web/) as static files, and
error handlers that turn every failure into JSON `{"detail": "..."}` naming the field (no traceback
ever reaches a user)."""

from __future__ import annotations

import threading
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from types import FrameType
from typing import Any

import uvicorn
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles

from explorer.common import disk_cache
from explorer.errors import UnknownNameError, UserError
from explorer.log import get_logger

from . import (
    routes_bench,
    routes_feed,
    routes_interventions,
    routes_missions,
    routes_replay,
    routes_scenes,
    routes_stream,
    routes_system,
)
from .body_limit import BodyLimit
from .deps import Console
from .feed import Feed
from .guard import RequestGuard, server_names
from .records import Records
from .replay import ReplayCache
from .routes_fallback import fallback_route
from .runner import MissionFactory, MissionRunner, real_mission
from .scene_catalog import SceneCatalog
from .schemas import NAME_PATTERN
from .settings import Settings

log = get_logger(__name__)

WEB_DIR = Path(__file__).resolve().parent.parent / "web"


def _field_errors(exc: RequestValidationError) -> str:
    parts = []
    for err in exc.errors():
        loc = [str(p) for p in err.get("loc", ()) if p not in ("body", "query", "path")]
        msg = str(err.get("msg", "invalid")).removeprefix("Value error, ")
        if err.get("type") == "string_pattern_mismatch" and (err.get("ctx") or {}).get("pattern") == NAME_PATTERN:
            shown = str(err.get("input", ""))[:40]
            msg = f"expected a name of letters, digits, '-' and '_' (at most 64), got {shown!r}"
        parts.append(f"{'.'.join(loc) or 'request'}: {msg}")
    return "; ".join(parts)


def _install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(RequestValidationError)
    async def _validation(_: Request, exc: RequestValidationError) -> JSONResponse:
        return JSONResponse({"detail": _field_errors(exc)}, status_code=422)

    @app.exception_handler(UnknownNameError)
    async def _unknown(_: Request, exc: UnknownNameError) -> JSONResponse:
        return JSONResponse({"detail": f"{exc.what}: {exc}"}, status_code=404)

    @app.exception_handler(UserError)
    async def _user(_: Request, exc: UserError) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, status_code=getattr(exc, "status", 422))

    @app.exception_handler(Exception)
    async def _internal(request: Request, exc: Exception) -> JSONResponse:
        log.exception("internal error on %s %s", request.method, request.url.path)
        detail = f"internal error ({type(exc).__name__}); the server log has the details"
        return JSONResponse({"detail": detail}, status_code=500)


def create_app(settings: Settings, *, mission_factory: MissionFactory = real_mission,
               scene3d: Any | None = None, warm_scene: bool = False) -> FastAPI:
    """Build the app. `mission_factory(scene, config)` makes the mission (tests may pass their own);
    `scene3d` is the viser scene (server.scene3d.Scene3D) or None; `warm_scene` computes the default
    scene's ground truth and preview in the background so the first page load is quick."""
    settings.ensure_dirs()
    disk_cache.configure(settings.cache_dir, settings.max_cache_bytes)  # meshes and ground truth too
    records = Records(settings.records_path)
    catalog = SceneCatalog(settings.uploads_dir, settings.cache_dir, settings.max_upload_bytes,
                           settings.max_cache_bytes, settings.max_uploaded_scenes)
    feed = Feed()
    runner = MissionRunner(records, settings.missions_dir, mission_factory,
                           sinks=[scene3d] if scene3d is not None else [], max_wall_s=settings.max_mission_wall_s,
                           feed=feed)
    console = Console(settings=settings, records=records, catalog=catalog, runner=runner, scene3d=scene3d,
                      feed=feed, replays=ReplayCache(settings.missions_dir))

    @asynccontextmanager
    async def lifespan(_: FastAPI) -> AsyncIterator[None]:
        if warm_scene:
            threading.Thread(target=_warm, args=(catalog, settings.default_scene), daemon=True).start()
        yield
        runner.shutdown()
        disk_cache.configure(None)

    # The stock Swagger page loads its scripts from a CDN; this machine is offline, so /docs is a small
    # page of our own (web/apidocs.html) that renders /openapi.json.
    app = FastAPI(title="Mine Explorer console", version="0.1.0", lifespan=lifespan, docs_url=None,
                  redoc_url=None, description="Start, watch and inspect autonomous drone missions in mine scenes.")

    @app.get("/docs", include_in_schema=False)
    def api_docs() -> FileResponse:
        return FileResponse(WEB_DIR / "apidocs.html", media_type="text/html")

    app.state.console = console
    _truthful_openapi(app, settings)
    app.add_middleware(BodyLimit, upload_bytes=settings.max_upload_bytes)
    app.add_middleware(RequestGuard, names=server_names(settings.host, settings.allowed_hosts))  # outermost
    _install_error_handlers(app)
    # the stream's and the replay's paths before routes_missions' {filename}
    routers = (routes_system, routes_feed, routes_scenes, routes_stream, routes_replay, routes_interventions,
               routes_missions, routes_bench)
    for module in routers:
        app.include_router(module.router)
    app.router.routes.append(fallback_route(app.openapi, [routes_missions.unknown_file_detail]))
    if WEB_DIR.is_dir():
        app.mount("/", StaticFiles(directory=WEB_DIR, html=True), name="web")
    return app


MUTATING = ("post", "put", "patch", "delete")


def _truthful_openapi(app: FastAPI, settings: Settings) -> None:
    """FastAPI's schema, corrected where it does not say what this API does. It declares a 422 of its
    own validation-error shape (a list) for every operation with a path parameter; every operation that
    can answer 422 declares our `{"detail": "..."}` instead, so the rest are removed with that shape.
    When this server requires the token (off loopback), every mutating operation says so: it takes
    `Authorization: Bearer <token>` or `X-Explorer-Token: <token>`; on loopback none is declared."""
    build = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is not None:
            return app.openapi_schema
        schema = build()
        for item in schema.get("paths", {}).values():
            for method, operation in item.items():
                responses = operation.get("responses", {})
                if "HTTPValidationError" in str(responses.get("422", "")):
                    del responses["422"]
                if settings.requires_token and method in MUTATING:
                    operation["security"] = [{"bearer": []}, {"header": []}]
        components = schema.setdefault("components", {})
        for name in ("HTTPValidationError", "ValidationError"):
            components.get("schemas", {}).pop(name, None)
        if settings.requires_token:
            components["securitySchemes"] = {
                "bearer": {"type": "http", "scheme": "bearer", "description": "the token `explorer serve` printed"},
                "header": {"type": "apiKey", "in": "header", "name": "X-Explorer-Token"},
            }
        return schema

    app.openapi = openapi  # type: ignore[method-assign]


def _warm(catalog: SceneCatalog, name: str) -> None:
    try:
        catalog.ground_truth(name)
        catalog.preview_png(name)
    except Exception:
        log.warning("could not prepare scene %s in advance", name, exc_info=True)


class StoppingServer(uvicorn.Server):
    """uvicorn's server that, on Ctrl+C / SIGTERM, first tells the console it is stopping. Why: a page
    following a mission holds that mission's event stream open, and uvicorn waits for open requests
    before the app's shutdown aborts the mission: without this, Ctrl+C hung for as long as the mission
    flew. `stopping`: the Console's event (live streams end when it is set)."""

    def __init__(self, config: uvicorn.Config, stopping: threading.Event) -> None:
        super().__init__(config)
        self.stopping = stopping

    def handle_exit(self, sig: int, frame: FrameType | None) -> None:
        self.stopping.set()
        super().handle_exit(sig, frame)
