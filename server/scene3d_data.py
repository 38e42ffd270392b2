"""What the 3D view has learnt from the mission's events since its last flush: plain data filled in
the runner thread, read by `scene3d.Scene3D.flush`. No viser here.

The fused cloud is kept down-sampled to one point per `CLOUD_VOXEL_M` cell (a sorted array of packed
cell keys answers "seen before?" by binary search), capped at `CLOUD_MAX_POINTS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from explorer.common.events import Event, FrontiersEvent, MoveEvent, PlanEvent, RegionEvent, ScanEvent
from explorer.scene.model import Hazard, Scene

from . import conversions as conv

CLOUD_VOXEL_M = 0.1
CLOUD_MAX_POINTS = 250_000
TRAJECTORY_STEP_M = 0.05


@dataclass
class EventData:
    """Pending 3D data. `cloud`: (k, 3) float32 fused returns; `trajectory`: flown positions;
    `plan`: (k, 3) the last planned path; `frontiers`: (c, 3) cluster centroids; `region_boxes`:
    region id -> (bbox_min, bbox_max); `hazards_seen`: hazards a scan reported, not drawn yet;
    `dirty`: which light layers changed ("drone", "trajectory", "plan", "frontiers", "graph", "hazards")."""

    cloud_chunks: list[np.ndarray] = field(default_factory=list)
    cloud: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.float32))
    cloud_keys: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # sorted cell keys
    position: np.ndarray | None = None
    trajectory: list[np.ndarray] = field(default_factory=list)
    plan: np.ndarray | None = None
    frontiers: np.ndarray | None = None
    hazards_seen: list[Hazard] = field(default_factory=list)
    region_boxes: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    dirty: set[str] = field(default_factory=set)

    def take(self, event: Event, scene: Scene | None, hazards_shown: set[str]) -> None:
        """Note what `event` changes (cheap: no copies of the map, no viser calls)."""
        if isinstance(event, ScanEvent):
            if len(event.points):
                self.cloud_chunks.append(np.asarray(event.points, np.float32))
            if scene is not None:
                self._reveal_hazards(event, scene, hazards_shown)
        elif isinstance(event, MoveEvent):
            self.position = np.asarray(event.position, np.float32)
            if not self.trajectory or np.linalg.norm(self.trajectory[-1] - self.position) > TRAJECTORY_STEP_M:
                self.trajectory.append(self.position.copy())
            self.dirty.update(("drone", "trajectory"))
        elif isinstance(event, PlanEvent):
            self.plan = np.asarray(event.path, np.float32).reshape(-1, 3)
            self.dirty.add("plan")
        elif isinstance(event, FrontiersEvent):
            cents = [c.get("centroid") for c in event.clusters if c.get("centroid") is not None]
            self.frontiers = np.asarray(cents, np.float32).reshape(-1, 3)
            self.dirty.add("frontiers")
        elif isinstance(event, RegionEvent):
            self._note_region(event.region)
            self.dirty.add("graph")
        elif event.kind in ("decision", "status"):
            self.dirty.add("graph")

    def _note_region(self, region: dict[str, Any]) -> None:
        rid, lo, hi = region.get("id"), region.get("bbox_min"), region.get("bbox_max")
        if rid is not None and lo is not None and hi is not None:
            self.region_boxes[str(rid)] = (np.asarray(lo, float), np.asarray(hi, float))

    def _reveal_hazards(self, event: ScanEvent, scene: Scene, shown: set[str]) -> None:
        """A hazard box is drawn once a scan reported its kind within sensor range of it: the view
        shows hazards as the drone sensed them, not the scene's ground truth."""
        if event.vision == "clear" and event.gas != "flammable":
            return
        origin = np.asarray(event.origin, float)
        pending = {h.name for h in self.hazards_seen}
        for hz in scene.hazards:
            if hz.name in shown or hz.name in pending:
                continue
            matches = (hz.vision is not None and hz.vision == event.vision) or \
                (hz.gas == "flammable" and event.gas == "flammable")
            nearest = np.clip(origin, hz.box.min, hz.box.max)
            if matches and np.linalg.norm(nearest - origin) <= scene.sensor.range_m:
                self.hazards_seen.append(hz)
                self.dirty.add("hazards")

    def merge_cloud(self) -> np.ndarray | None:
        """Fold the pending scan points into the fused cloud; the new cloud, or None if unchanged."""
        chunks, self.cloud_chunks = self.cloud_chunks, []  # swap: the runner thread may append meanwhile
        room = CLOUD_MAX_POINTS - len(self.cloud)
        if not chunks or room <= 0:
            return None
        points = np.concatenate(chunks)
        keys, first = np.unique(conv.voxel_keys(points, CLOUD_VOXEL_M), return_index=True)
        known = self.cloud_keys
        at = np.minimum(np.searchsorted(known, keys), max(len(known) - 1, 0))
        fresh = np.ones(len(keys), bool) if len(known) == 0 else known[at] != keys
        if not fresh.any():
            return None
        take = np.flatnonzero(fresh)[:room]
        self.cloud_keys = np.sort(np.concatenate([known, keys[take]]))
        self.cloud = np.concatenate([self.cloud, points[np.sort(first[take])]])
        return self.cloud
