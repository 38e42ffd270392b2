"""Deployment settings: one validated object for everything that depends on where the console runs.

Mission parameters never live here: they travel in the mission request. The settings say where the
servers listen, where records and uploaded scenes are kept, and which token guards the mutating
endpoints when the API is reachable from other machines.
"""

from __future__ import annotations

import ipaddress
import os
import secrets
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

TOKEN_ENV = "EXPLORER_TOKEN"
LOOPBACK_NAMES = {"localhost", "127.0.0.1", "::1"}


def is_loopback(host: str) -> bool:
    """True when `host` only accepts connections from this machine."""
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class Settings(BaseModel):
    """Where the console listens and keeps its data.

    host:             address both servers bind to (loopback by default).
    port:             FastAPI / uvicorn port (the browser console and REST API).
    viser_port:       port of the viser 3D server, embedded by the console in an iframe.
    data_dir:         records (SQLite), event logs, mission artefacts, uploaded scenes.
    default_scene:    the scene the console selects and shows first.
    token:            required on mutating endpoints when `host` is not loopback; None = no check.
    max_upload_bytes: the total size an uploaded scene (yaml plus meshes) may have.
    max_uploaded_scenes: how many uploaded scenes the data dir keeps (each up to `max_upload_bytes`).
    max_cache_bytes:  what the caches under `data_dir/cache` (meshes, ground truth, previews) may
                      take on disk; the least recently used files are evicted beyond it.
    viser_url:        the URL the browser uses for the 3D view; None = same host, `viser_port`.
    max_mission_wall_s: a mission still flying after this many wall-clock seconds is aborted.
    allowed_hosts:    host names (besides IP addresses, localhost and this machine's name) that
                      requests may carry in their Host header (server.guard: DNS rebinding).
    bench_dir:        the folder whose results stores (`explorer bench --out`) the Bench page shows;
                      None = `data_dir/bench`.
    """

    model_config = ConfigDict(frozen=True)

    host: str = "127.0.0.1"
    port: int = Field(8000, ge=1, le=65535)
    viser_port: int = Field(8080, ge=1, le=65535)
    data_dir: Path = Path("out/console")
    default_scene: str = "mine"
    token: str | None = None
    max_upload_bytes: int = Field(50 * 1024 * 1024, gt=0)
    max_cache_bytes: int = Field(1024**3, gt=0)
    max_uploaded_scenes: int = Field(200, ge=0)
    viser_url: str | None = None
    max_mission_wall_s: float = Field(3600.0, gt=0, le=7 * 86400)
    allowed_hosts: tuple[str, ...] = ()
    bench_dir: Path | None = None

    @field_validator("host")
    @classmethod
    def _host_not_empty(cls, value: str) -> str:
        if not value.strip():
            raise ValueError("host: expected an address such as 127.0.0.1")
        return value.strip()

    @model_validator(mode="after")
    def _ports_differ(self) -> Settings:
        if self.port == self.viser_port:
            raise ValueError(f"port and viser_port must differ (both {self.port})")
        return self

    @property
    def requires_token(self) -> bool:
        """Mutating endpoints need the token when the API is reachable from other machines."""
        return self.token is not None

    @property
    def records_path(self) -> Path:
        return self.data_dir / "records.sqlite"

    @property
    def missions_dir(self) -> Path:
        return self.data_dir / "missions"

    @property
    def uploads_dir(self) -> Path:
        return self.data_dir / "scenes"

    @property
    def bench_root(self) -> Path:
        return self.bench_dir if self.bench_dir is not None else self.data_dir / "bench"

    @property
    def cache_dir(self) -> Path:
        return self.data_dir / "cache"

    def ensure_dirs(self) -> None:
        for path in (self.data_dir, self.missions_dir, self.uploads_dir, self.cache_dir):
            path.mkdir(parents=True, exist_ok=True)


def make_settings(host: str = "127.0.0.1", token: str | None = None, **kwargs: object) -> Settings:
    """Settings for `explorer serve`: off loopback a token is always set (the one given, else
    EXPLORER_TOKEN, else a fresh random one); on loopback only when one is given explicitly."""
    if not is_loopback(host):
        token = token or os.environ.get(TOKEN_ENV) or secrets.token_urlsafe(18)
    return Settings(host=host, token=token, **kwargs)  # type: ignore[arg-type]
