"""/api/health, the 3D view's layers (/api/scene3d/layers) and its camera (/api/scene3d/camera)."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException

from . import schemas
from .deps import ConsoleDep, TokenDep

router = APIRouter(prefix="/api", tags=["system"])


@router.get("/health", response_model=schemas.Health, responses=schemas.error_responses(400))
async def health(console: ConsoleDep) -> schemas.Health:
    runner = console.runner
    current = runner.current
    settings = console.settings
    viser_url = settings.viser_url
    if viser_url is None and console.scene3d is not None:
        viser_url = f":{settings.viser_port}"  # the page puts its own host in front
    return schemas.Health(
        version="0.1.0", mission_running=runner.busy(), current_mission=current.id if current else None,
        viser_url=viser_url, token_required=settings.requires_token, default_scene=settings.default_scene)


def _scene3d(console: ConsoleDep):  # noqa: ANN202
    if console.scene3d is None:
        raise HTTPException(404, "scene3d: the 3D view is not running in this server")
    return console.scene3d


@router.get("/scene3d/layers", response_model=list[schemas.LayerOut], responses=schemas.error_responses(400, 404))
def layers(console: ConsoleDep) -> list[schemas.LayerOut]:
    return [schemas.LayerOut(**layer) for layer in _scene3d(console).layers()]


@router.put("/scene3d/layers/{name}", response_model=schemas.LayerOut,
            responses=schemas.error_responses(400, 401, 403, 404, 413, 422))
def set_layer(name: str, body: schemas.LayerUpdate, console: ConsoleDep, _: TokenDep) -> schemas.LayerOut:
    view = _scene3d(console)
    known = [layer["name"] for layer in view.layers()]
    if name not in known:
        raise HTTPException(404, f"layer: unknown layer {name!r}; expected one of: {', '.join(known)}")
    return schemas.LayerOut(**view.set_layer_visible(name, body.visible))


@router.get("/scene3d/camera", response_model=schemas.CameraOut, responses=schemas.error_responses(400, 404))
def camera(console: ConsoleDep) -> schemas.CameraOut:
    return schemas.CameraOut(follow=_scene3d(console).follow)


@router.put("/scene3d/camera", response_model=schemas.CameraOut,
            responses=schemas.error_responses(400, 401, 403, 404, 413, 422))
def set_camera(body: schemas.CameraOut, console: ConsoleDep, _: TokenDep) -> schemas.CameraOut:
    """`follow`: every viewer's camera follows the drone (keeping its offset), live and in replay."""
    return schemas.CameraOut(follow=_scene3d(console).set_follow(body.follow))
