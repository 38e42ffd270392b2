"""Records a mission as it flies into one MCAP file (foxglove-sdk's writer, Foxglove's schemas): what a
robotics viewer draws and what the console's replay reads back (see `topics` for the channels).

Why it stays small: a scan's returns are kept at the map's resolution, once a cell (a cell seen again
is not written again), so the cloud grows with the space explored, not with the scans; chunks are
compressed (zstd) and closed every `chunk_bytes` of messages, so a file torn by a crash loses at most
its last chunk; the status, graph and flown-path messages are spaced out on simulated time.

The recorder is a sink: `on_event(event, mission)` for every event of `Mission.run()` (in that thread),
then `close(mission)`. It reads the mission's state, semantic graph and world model (sensed hazards,
operator zones) where the mission has them; a stand-in mission without them records what it has.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import foxglove
import numpy as np
from foxglove.channels import (
    FrameTransformChannel,
    LogChannel,
    PointCloudChannel,
    PoseInFrameChannel,
    SceneUpdateChannel,
)
from foxglove.mcap import MCAPCompression, MCAPWriteOptions

from explorer.common.events import (
    DecisionEvent,
    EndEvent,
    Event,
    FrontiersEvent,
    InterventionEvent,
    MoveEvent,
    PlanEvent,
    RegionEvent,
    ScanEvent,
    StatusEvent,
)
from explorer.common.jsonable import finite_json
from explorer.knowledge import graph_to_json
from explorer.log import get_logger
from explorer.recording import foxglove_msgs as fx
from explorer.recording import topics
from explorer.recording.view import light_view

log = get_logger(__name__)


@dataclass(frozen=True)
class RecorderParams:
    """chunk_bytes: uncompressed bytes of messages a chunk holds before it is compressed and written;
    256 KiB compressed a `mine` mission within 4 % of 1 MiB chunks and bounds what a crash loses.
    status_period_s / graph_period_s: simulated seconds between two status / graph snapshots (a
    decision or the end always writes one). trajectory_stretch_s: simulated seconds of flight per
    entity of the flown path. compression_level: zstd's level (0: its default)."""

    chunk_bytes: int = 256 * 1024
    status_period_s: float = 1.0
    graph_period_s: float = 2.0
    trajectory_stretch_s: float = 10.0
    compression_level: int = 0


def _json(value: Any) -> bytes:
    return json.dumps(finite_json(value), separators=(",", ":"), allow_nan=False).encode()


def status_of(state: Any) -> dict[str, Any]:
    """A mission's state (MissionState or a stand-in) as the `/status` message."""
    position = getattr(state, "position", None)
    return {"phase": str(getattr(state, "phase", "") or ""), "time_s": float(getattr(state, "time_s", 0.0) or 0.0),
            "position": None if position is None else [float(v) for v in np.asarray(position).reshape(3)],
            "battery_remaining_s": getattr(state, "battery_remaining_s", None),
            "coverage": getattr(state, "coverage", None), "free_volume_m3": getattr(state, "free_volume_m3", None),
            "current_region": getattr(state, "current_region", None)}


class MissionRecorder:
    """One mission's MCAP recording at `path` (overwritten). `mission_info`: the metadata record
    (scene, strategy, seed, budget_s, ...: strings or numbers); `resolution_m`: the map's voxel size,
    the cell in which returns are kept once."""

    def __init__(self, path: str | Path, mission_info: dict[str, Any], resolution_m: float,
                 params: RecorderParams | None = None, start_ns: int | None = None) -> None:
        self.path = Path(path)
        self.params = params or RecorderParams()
        self.resolution_m = float(resolution_m)
        self.start_ns = time.time_ns() if start_ns is None else int(start_ns)
        self._context = foxglove.Context()
        options = MCAPWriteOptions(compression=MCAPCompression.Zstd, chunk_size=self.params.chunk_bytes,
                                   compression_level=self.params.compression_level, compression_threads=0,
                                   profile=topics.PROFILE)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = foxglove.open_mcap(self.path, allow_overwrite=True, context=self._context,
                                          writer_options=options)
        ctx = self._context
        self._points = PointCloudChannel(topics.POINTS, context=ctx)
        self._frontiers = PointCloudChannel(topics.FRONTIERS, context=ctx)
        self._pose = PoseInFrameChannel(topics.POSE, context=ctx)
        self._tf = FrameTransformChannel(topics.TF, context=ctx)
        self._scenes = {topic: SceneUpdateChannel(topic, context=ctx)
                        for topic in (topics.PLAN, topics.TRAJECTORY, topics.REGIONS, topics.GRAPH_SCENE, topics.ZONES)}
        self._log = LogChannel(topics.LOG, context=ctx)
        self._json = {topic: foxglove.Channel(topic, schema=schema, context=ctx)
                      for topic, schema in topics.JSON_SCHEMAS.items()}
        info = {k: "" if v is None else str(v) for k, v in mission_info.items()}
        self._writer.write_metadata(topics.METADATA, {**info, "start_ns": str(self.start_ns),
                                                      "resolution_m": repr(self.resolution_m)})
        self._cells: set[int] = set()
        self._boxes: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._regions_drawn: set[str] = set()
        self._stretch: list[np.ndarray] = []
        self._stretch_start_s = 0.0
        self._stretches = 0
        self._status_at = -math.inf
        self._graph_at = -math.inf
        self._graph_dirty = False
        self._zones_key: tuple = ()
        self._time_s = 0.0
        self.messages = 0
        self.closed = False

    # -- events ---------------------------------------------------------------------------------------

    def on_event(self, event: Event, mission: Any) -> None:
        """Record one event (and, when due, the status, the graph, a stretch of the flown path)."""
        if self.closed:
            return
        t_s = float(event.time_s)
        self._time_s = max(self._time_s, t_s)
        t_ns = topics.log_time_ns(self.start_ns, t_s)
        milestone = isinstance(event, StatusEvent | DecisionEvent | InterventionEvent | EndEvent)
        if isinstance(event, ScanEvent):
            self._scan(event, t_ns)
        elif isinstance(event, MoveEvent):
            self._move(event, t_s, t_ns)
        elif isinstance(event, DecisionEvent):
            self._send_json(topics.DECISIONS, event.to_dict(), t_ns)
            self._graph_dirty = True
        else:
            self._send_json(topics.EVENTS, event.to_dict(), t_ns)
        if isinstance(event, PlanEvent) and len(event.path):
            self._scene(topics.PLAN, [fx.path_entity("plan", event.path, t_ns, (1.0, 0.59, 0.12), 4.0)], t_ns)
        elif isinstance(event, FrontiersEvent):
            cents = [c["centroid"] for c in event.clusters if c.get("centroid") is not None]
            self._log_msg(self._frontiers, fx.point_cloud(np.asarray(cents, float).reshape(-1, 3), t_ns), t_ns)
        elif isinstance(event, RegionEvent):
            self._note_region(event.region)
            self._graph_dirty = True
        elif isinstance(event, StatusEvent) and (event.message or event.phase):
            self._log_msg(self._log, fx.log_line(f"[{event.phase}] {event.message}".strip(), t_ns), t_ns)
        elif isinstance(event, InterventionEvent):
            self._send_json(topics.INTERVENTIONS, event.to_dict(), t_ns)
            level = "info" if event.applied else "warning"
            self._log_msg(self._log, fx.log_line(f"operator: {event.message}", t_ns, level, "operator"), t_ns)
        elif isinstance(event, EndEvent):
            self._log_msg(self._log, fx.log_line(f"end: {event.reason}", t_ns), t_ns)
        self._snapshots(mission, t_s, t_ns, milestone)

    def _scan(self, event: ScanEvent, t_ns: int) -> None:
        light = {"kind": event.kind, "time_s": float(event.time_s), "origin": np.asarray(event.origin).tolist(),
                 "points": int(len(event.points)), "vision": event.vision, "gas": event.gas}
        self._send_json(topics.EVENTS, light, t_ns)
        fresh = self._fresh_points(np.asarray(event.points, np.float32).reshape(-1, 3))
        if len(fresh):
            self._log_msg(self._points, fx.point_cloud(fresh, t_ns), t_ns)

    def _fresh_points(self, points: np.ndarray) -> np.ndarray:
        """The first of `points` in each map cell never recorded before ((k, 3) float32)."""
        if not len(points):
            return points
        cells = np.floor(points.astype(np.float64) / self.resolution_m).astype(np.int64) + (1 << 20)
        keys = (cells[:, 0] << 42) | (cells[:, 1] << 21) | cells[:, 2]
        unique, first = np.unique(keys, return_index=True)
        seen = self._cells
        new = [i for i, key in zip(first.tolist(), unique.tolist(), strict=True) if key not in seen]
        seen.update(int(keys[i]) for i in new)
        return points[np.sort(np.asarray(new, np.int64))] if new else points[:0]

    def _move(self, event: MoveEvent, t_s: float, t_ns: int) -> None:
        self._send_json(topics.EVENTS, event.to_dict(), t_ns)
        position = np.asarray(event.position, float).reshape(3)
        self._log_msg(self._pose, fx.pose_in_frame(position, t_ns), t_ns)
        self._log_msg(self._tf, fx.drone_transform(position, t_ns), t_ns)
        if not self._stretch:
            self._stretch_start_s = t_s
        self._stretch.append(position)
        if t_s - self._stretch_start_s >= self.params.trajectory_stretch_s:
            self._flush_stretch(t_ns)
            self._stretch_start_s = t_s

    def _flush_stretch(self, t_ns: int) -> None:
        if len(self._stretch) >= 2:
            entity = fx.path_entity(f"trajectory/{self._stretches}", np.asarray(self._stretch), t_ns, (0.24, 0.86, 1.0))
            self._scene(topics.TRAJECTORY, [entity], t_ns)
            self._stretches += 1
        self._stretch = self._stretch[-1:]  # the next stretch starts where this one ended

    def _note_region(self, region: dict[str, Any]) -> None:
        rid, lo, hi = region.get("id"), region.get("bbox_min"), region.get("bbox_max")
        if rid is not None and lo is not None and hi is not None:
            self._boxes[str(rid)] = (np.asarray(lo, float), np.asarray(hi, float))

    # -- snapshots ------------------------------------------------------------------------------------

    def _snapshots(self, mission: Any, t_s: float, t_ns: int, milestone: bool) -> None:
        state = getattr(mission, "state", None)
        if state is not None and (milestone or t_s - self._status_at >= self.params.status_period_s):
            self._status_at = t_s
            self._send_json(topics.STATUS, status_of(state), t_ns)
        graph = getattr(mission, "graph", None)
        due = milestone or t_s - self._graph_at >= self.params.graph_period_s
        if graph is not None and self._graph_dirty and due:
            self._graph_at, self._graph_dirty = t_s, False
            self._send_json(topics.GRAPH_JSON, graph_to_json(graph), t_ns)
            self._draw_graph(graph, t_ns)
        self._draw_zones(mission, t_ns)

    def _draw_graph(self, graph: Any, t_ns: int) -> None:
        view = light_view(graph)
        entities = [fx.region_entity(n, self._boxes.get(n["id"]), t_ns) for n in view["nodes"]]
        ids = {n["id"] for n in view["nodes"]}
        gone = [f"region/{rid}" for rid in self._regions_drawn - ids]
        self._regions_drawn = ids
        self._scene(topics.REGIONS, entities, t_ns, gone)
        self._scene(topics.GRAPH_SCENE, [fx.graph_entity(view, t_ns)], t_ns)

    def _draw_zones(self, mission: Any, t_ns: int) -> None:
        """The sensed hazard cells and the operator's no-go boxes, whenever either changed."""
        world = getattr(mission, "world", None)
        hazards = getattr(world, "hazards", None)
        zones = getattr(world, "no_go", None)
        cells = hazards.cell_count if hazards is not None else 0
        boxes = zones.boxes() if zones is not None else []
        key = (cells, tuple((b.name, tuple(b.min), tuple(b.max)) for b in boxes))
        if key == self._zones_key:
            return
        self._zones_key = key
        entities = []
        if hazards is not None and cells:
            centres, _ = hazards.cells()
            half = hazards.cell_m / 2
            entities.append(fx.cubes_entity("hazards", [(c - half, c + half) for c in centres],
                                            (0.92, 0.27, 0.27), 0.35, t_ns))
        if boxes:
            entities.append(fx.cubes_entity("no_go", [(b.min, b.max) for b in boxes], (1.0, 0.3, 0.6), 0.25, t_ns))
        self._scene(topics.ZONES, entities, t_ns)

    # -- writing --------------------------------------------------------------------------------------

    def _send_json(self, topic: str, value: Any, t_ns: int) -> None:
        self._json[topic].log(_json(value), log_time=t_ns)
        self.messages += 1

    def _scene(self, topic: str, entities: list, t_ns: int, deleted: list[str] | None = None) -> None:
        self._log_msg(self._scenes[topic], fx.scene_update(entities, deleted or (), t_ns), t_ns)

    def _log_msg(self, channel: Any, message: Any, t_ns: int) -> None:
        channel.log(message, log_time=t_ns)
        self.messages += 1

    def close(self, mission: Any = None) -> Path:
        """The last stretch of the flown path, the final status and graph; then the file's summary."""
        if self.closed:
            return self.path
        try:
            t_ns = topics.log_time_ns(self.start_ns, self._time_s)
            self._flush_stretch(t_ns)
            if mission is not None:
                self._graph_dirty = True
                self._snapshots(mission, self._time_s, t_ns, milestone=True)
        finally:
            self.closed = True
            self._writer.close()
        log.info("recorded %d messages to %s (%.1f MB)", self.messages, self.path, self.path.stat().st_size / 1e6)
        return self.path
