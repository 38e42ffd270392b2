"""Scenes: the scene.yaml format, loading and meshing (`load_scene`, `list_scenes`), procedural tunnel
networks and the random mine generator. The dataclasses live in `explorer.scene.model`."""

from explorer.scene.loader import list_scenes, load_scene, resolve_scene_path, scene_dirs, scene_from_mesh
from explorer.scene.model import (
    GAS_VALUES,
    VISION_VALUES,
    Box,
    ChamberSpec,
    Hazard,
    MissionPreset,
    NetworkSpec,
    RobotSpec,
    Scene,
    SensorSpec,
    TunnelSpec,
)

__all__ = [
    "GAS_VALUES",
    "VISION_VALUES",
    "Box",
    "ChamberSpec",
    "Hazard",
    "MissionPreset",
    "NetworkSpec",
    "RobotSpec",
    "Scene",
    "SensorSpec",
    "TunnelSpec",
    "list_scenes",
    "load_scene",
    "resolve_scene_path",
    "scene_dirs",
    "scene_from_mesh",
]
