"""The mission's data as Foxglove messages (foxglove-sdk's schemas): point clouds, poses, scene entities
for paths, regions, the semantic graph and zones, and log lines. Pure functions of arrays and dicts;
all positions in metres in the `map` frame (the world frame, z up)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from foxglove.messages import (
    Color,
    CubePrimitive,
    FrameTransform,
    LinePrimitive,
    LinePrimitiveLineType,
    Log,
    LogLevel,
    PackedElementField,
    PackedElementFieldNumericType,
    Point3,
    PointCloud,
    Pose,
    PoseInFrame,
    Quaternion,
    SceneEntity,
    SceneEntityDeletion,
    SceneEntityDeletionType,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    Timestamp,
    Vector3,
)

from explorer.recording.topics import DRONE_FRAME, FRAME

STATE_COLOURS: dict[str, tuple[float, float, float]] = {  # as the console draws them
    "current": (1.0, 0.77, 0.0), "explored": (0.24, 0.78, 0.47), "unexplored": (0.31, 0.59, 1.0),
    "infeasible": (0.92, 0.27, 0.27),
}
_XYZ = [PackedElementField(name=name, offset=4 * i, type=PackedElementFieldNumericType.Float32)
        for i, name in enumerate("xyz")]
_IDENTITY = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
# the 12 edges of a box, as pairs of its corners (corner bits: x, y, z)
_BOX_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]


def stamp(time_ns: int) -> Timestamp:
    return Timestamp(sec=time_ns // 1_000_000_000, nsec=time_ns % 1_000_000_000)


def _pose(position: Iterable[float]) -> Pose:
    x, y, z = (float(v) for v in position)
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=_IDENTITY)


def _colour(rgb: tuple[float, float, float], alpha: float = 1.0) -> Color:
    return Color(r=rgb[0], g=rgb[1], b=rgb[2], a=alpha)


def point_cloud(points: np.ndarray, time_ns: int) -> PointCloud:
    """(n, 3) metres as a PointCloud of float32 x, y, z (12 bytes a point)."""
    data = np.ascontiguousarray(np.asarray(points, np.float32).reshape(-1, 3)).tobytes()
    return PointCloud(timestamp=stamp(time_ns), frame_id=FRAME, pose=_pose((0, 0, 0)), point_stride=12,
                      fields=_XYZ, data=data)


def pose_in_frame(position: Iterable[float], time_ns: int) -> PoseInFrame:
    return PoseInFrame(timestamp=stamp(time_ns), frame_id=FRAME, pose=_pose(position))


def drone_transform(position: Iterable[float], time_ns: int) -> FrameTransform:
    """The `drone` frame in the `map` frame (a viewer's 3D panel can follow it)."""
    x, y, z = (float(v) for v in position)
    return FrameTransform(timestamp=stamp(time_ns), parent_frame_id=FRAME, child_frame_id=DRONE_FRAME,
                          translation=Vector3(x=x, y=y, z=z), rotation=_IDENTITY)


def _points(path: np.ndarray) -> list[Point3]:
    return [Point3(x=float(x), y=float(y), z=float(z)) for x, y, z in np.asarray(path, float).reshape(-1, 3)]


def path_entity(entity_id: str, path: np.ndarray, time_ns: int, rgb: tuple[float, float, float],
                thickness_px: float = 3.0) -> SceneEntity:
    """A polyline ((k, 3) metres) as one entity with a line strip."""
    line = LinePrimitive(type=LinePrimitiveLineType.LineStrip, pose=_pose((0, 0, 0)), thickness=thickness_px,
                         scale_invariant=True, points=_points(path), color=_colour(rgb))
    return SceneEntity(timestamp=stamp(time_ns), frame_id=FRAME, id=entity_id, lines=[line])


def scene_update(entities: list[SceneEntity], deleted: Iterable[str] = (), time_ns: int = 0) -> SceneUpdate:
    deletions = [SceneEntityDeletion(timestamp=stamp(time_ns), type=SceneEntityDeletionType.MatchingId, id=d)
                 for d in deleted]
    return SceneUpdate(deletions=deletions, entities=entities)


def box_edges(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(24, 3): the 12 edges of the box [lo, hi] as pairs of points, for a line list."""
    corners = np.array([[hi[0] if c & 1 else lo[0], hi[1] if c & 2 else lo[1], hi[2] if c & 4 else lo[2]]
                        for c in range(8)], float)
    return np.concatenate([corners[[a, b]] for a, b in _BOX_EDGES])


def region_entity(node: dict[str, Any], box: tuple[np.ndarray, np.ndarray] | None, time_ns: int) -> SceneEntity:
    """A region (a graph-view node: id, position, state, label) as a wire box and its label."""
    rgb = STATE_COLOURS.get(node["state"], (0.6, 0.6, 0.6))
    centre = np.asarray(node["position"], float)
    lo, hi = box if box is not None else (centre - 0.5, centre + 0.5)
    wire = LinePrimitive(type=LinePrimitiveLineType.LineList, pose=_pose((0, 0, 0)), thickness=2.0,
                         scale_invariant=True, points=_points(box_edges(lo, hi)), color=_colour(rgb))
    label = TextPrimitive(pose=_pose(centre), billboard=True, font_size=14.0, scale_invariant=True,
                          color=_colour((1.0, 1.0, 1.0)), text=node["label"])
    return SceneEntity(timestamp=stamp(time_ns), frame_id=FRAME, id=f"region/{node['id']}", lines=[wire],
                       texts=[label])


def graph_entity(view: dict[str, Any], time_ns: int) -> SceneEntity:
    """The semantic graph (a graph view: nodes with position and state, edges) as spheres and lines."""
    where = {n["id"]: n["position"] for n in view["nodes"]}
    spheres = [SpherePrimitive(pose=_pose(n["position"]), size=Vector3(x=0.7, y=0.7, z=0.7),
                               color=_colour(STATE_COLOURS.get(n["state"], (0.6, 0.6, 0.6))))
               for n in view["nodes"]]
    segments = [p for e in view["edges"] if e["source"] in where and e["target"] in where
                for p in (where[e["source"]], where[e["target"]])]
    lines = [LinePrimitive(type=LinePrimitiveLineType.LineList, pose=_pose((0, 0, 0)), thickness=2.0,
                           scale_invariant=True, points=_points(np.asarray(segments)),
                           color=_colour((0.9, 0.9, 0.92)))] if segments else []
    return SceneEntity(timestamp=stamp(time_ns), frame_id=FRAME, id="graph", spheres=spheres, lines=lines)


def cubes_entity(entity_id: str, boxes: list[tuple[np.ndarray, np.ndarray]], rgb: tuple[float, float, float],
                 alpha: float, time_ns: int) -> SceneEntity:
    """Boxes ((min, max) metres each) as translucent cubes of one entity."""
    cubes = [CubePrimitive(pose=_pose((np.asarray(lo) + np.asarray(hi)) / 2),
                           size=Vector3(**dict(zip("xyz", (float(v) for v in np.asarray(hi) - np.asarray(lo)),
                                                   strict=True))),
                           color=_colour(rgb, alpha)) for lo, hi in boxes]
    return SceneEntity(timestamp=stamp(time_ns), frame_id=FRAME, id=entity_id, cubes=cubes)


def log_line(message: str, time_ns: int, level: str = "info", name: str = "mission") -> Log:
    levels = {"info": LogLevel.Info, "warning": LogLevel.Warning, "error": LogLevel.Error}
    return Log(timestamp=stamp(time_ns), level=levels.get(level, LogLevel.Info), message=message, name=name)
