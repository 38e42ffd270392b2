"""/api/scenes: the bundled and uploaded scenes, their details and previews, and uploads."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Path, Request
from fastapi.responses import FileResponse
from starlette.datastructures import UploadFile

from explorer.errors import SceneError
from explorer.log import get_logger

from . import conversions, schemas
from .deps import ConsoleDep, TokenDep
from .scene_catalog import UploadError

log = get_logger(__name__)
router = APIRouter(prefix="/api/scenes", tags=["scenes"])
SceneName = Annotated[str, Path(pattern=schemas.NAME_PATTERN, description="a scene's name")]


def _load_or_fail(console: ConsoleDep, name: str):  # noqa: ANN202
    try:
        return console.catalog.load(name)
    except SceneError as exc:
        raise HTTPException(422, f"scene {name}: {exc}") from None


UPLOAD_FORM = {"requestBody": {"required": True, "content": {"multipart/form-data": {"schema": {
    "type": "object", "required": ["files"], "properties": {"files": {
        "type": "array", "items": {"type": "string", "format": "binary"}, "minItems": 1, "maxItems": 16,
        "description": "one scene yaml (any name ending .yaml or .yml) and the mesh files it names"}}}}}}}


@router.get("", response_model=list[schemas.SceneSummary], responses=schemas.error_responses(400))
def list_scenes(console: ConsoleDep) -> list[schemas.SceneSummary]:
    out = []
    for name, origin in console.catalog.names():
        try:
            out.append(conversions.scene_summary(name, origin, console.catalog.load(name)))
        except SceneError as exc:
            log.warning("scene %s does not load: %s", name, exc)
    return out


@router.get("/{name}", response_model=schemas.SceneDetail, responses=schemas.error_responses(400, 404, 422))
def scene_detail(name: SceneName, console: ConsoleDep) -> schemas.SceneDetail:
    origin = console.catalog.origin(name)
    scene = _load_or_fail(console, name)
    try:
        volumes = console.catalog.ground_truth(name)
    except Exception:
        log.exception("ground truth of %s failed", name)
        volumes = None
    return conversions.scene_detail(name, origin, scene, volumes)


@router.get("/{name}/preview.png", response_class=FileResponse,
            responses={200: {"content": {"image/png": {}}}, **schemas.error_responses(400, 404, 422)})
def scene_preview(name: SceneName, console: ConsoleDep) -> FileResponse:
    console.catalog.origin(name)
    _load_or_fail(console, name)
    path = console.catalog.preview_png(name)
    return FileResponse(path, media_type="image/png", headers={"Cache-Control": "max-age=300"})


@router.post("", response_model=schemas.SceneSummary, status_code=201, openapi_extra=UPLOAD_FORM,
             responses=schemas.error_responses(400, 401, 403, 409, 413, 422, 507))
async def upload_scene(request: Request, console: ConsoleDep, _: TokenDep) -> schemas.SceneSummary:
    """Multipart form with field `files`: one scene yaml plus the mesh files it names. The scene is
    validated with the core loader before it is stored in the data dir."""
    limit = console.settings.max_upload_bytes  # the body itself is cut off while it streams (body_limit)
    files: list[tuple[str, bytes]] = []
    async with request.form(max_files=32, max_fields=32) as form:  # its spooled files go when it closes
        total = 0
        for upload in form.getlist("files"):
            if not isinstance(upload, UploadFile):
                raise HTTPException(422, "files: expected files (multipart/form-data), got a text field")
            data = await upload.read(limit + 1 - total)
            total += len(data)
            if total > limit:
                raise HTTPException(413, f"files: the upload is more than the limit of {limit} bytes")
            files.append((upload.filename or "", data))
    try:
        name = await _in_thread(console.catalog.upload, files)
    except UploadError as exc:
        raise HTTPException(exc.status, str(exc)) from None
    return conversions.scene_summary(name, "uploaded", console.catalog.load(name))


async def _in_thread(fn, *args):  # noqa: ANN001, ANN202
    from starlette.concurrency import run_in_threadpool

    return await run_in_threadpool(fn, *args)
