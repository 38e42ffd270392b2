"""The mission console: a thin shell over the core (FastAPI REST API, viser 3D view, mission runner).

`create_app(settings, ...)` builds the API; `Settings` / `make_settings` configure it; `MissionRunner`
flies one mission at a time; `Scene3D` is the live viser scene. See docs/console.md.
"""

from server.app import create_app
from server.runner import MissionRunner
from server.scene3d import Scene3D
from server.settings import Settings, make_settings

__all__ = ["MissionRunner", "Scene3D", "Settings", "create_app", "make_settings"]
