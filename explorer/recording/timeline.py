"""A recorded mission as a timeline: what was known at any moment of it (`Recording.frame_at`), and the
moments worth a mark (decisions, phase changes, interventions, the end).

Everything is kept sorted by simulated time, so a frame is a few binary searches and slices: the map
as it was then is the first `point_ends[i]` recorded points, the flown path the poses up to then, the
rest the last event of each kind before then.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class Frame:
    """The mission at `time_s`. `points`: (n, 3) float32 returns recorded so far (one per map cell);
    `trajectory`: (k, 3) positions flown; `position`: (3,) or None; `plan`: (m, 3) the last planned
    path or None; `frontiers`: (c, 3) the last frontier centroids; `region_boxes`: region id ->
    (bbox_min, bbox_max); `status`, `decision` (the last DecisionEvent as a dict), `graph` (the last
    semantic graph JSON), `coverage_curve` ([[t, c], ...]), `interventions` (their events so far)."""

    time_s: float
    points: np.ndarray
    trajectory: np.ndarray
    position: np.ndarray | None
    plan: np.ndarray | None
    frontiers: np.ndarray
    region_boxes: dict[str, tuple[np.ndarray, np.ndarray]]
    status: dict[str, Any] | None
    decision: dict[str, Any] | None
    graph: dict[str, Any] | None
    coverage_curve: list[list[float]]
    interventions: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class Recording:
    """A mission read back from its MCAP file. `events`: every event but decisions, in time order (as
    the live stream has them); `decisions`: the DecisionEvents; `statuses`: state snapshots; `graphs`:
    (time_s, semantic graph JSON); `points`: (N, 3) float32 and `point_ends`: (m,) the end of each
    recorded chunk of points in it, at `point_times` (m,); `poses`: (p, 3) at `pose_times` (p,).
    `torn`: the file ended before its summary (a crash): it holds its complete chunks."""

    info: dict[str, str]
    events: list[dict[str, Any]]
    decisions: list[dict[str, Any]]
    statuses: list[dict[str, Any]]
    graphs: list[tuple[float, dict[str, Any]]]
    point_times: np.ndarray
    point_ends: np.ndarray
    points: np.ndarray
    pose_times: np.ndarray
    poses: np.ndarray
    torn: bool = False

    def __post_init__(self) -> None:
        self._event_times = [float(e["time_s"]) for e in self.events]
        self._decision_times = [float(d["time_s"]) for d in self.decisions]
        self._status_times = [float(s["time_s"]) for s in self.statuses]
        self._graph_times = [t for t, _ in self.graphs]
        self._by_kind: dict[str, list[int]] = {}
        for i, e in enumerate(self.events):
            self._by_kind.setdefault(str(e.get("kind")), []).append(i)

    @property
    def duration_s(self) -> float:
        """The last simulated time the recording holds."""
        ends = [self._event_times[-1] if self._event_times else 0.0,
                self._decision_times[-1] if self._decision_times else 0.0,
                self._status_times[-1] if self._status_times else 0.0,
                float(self.pose_times[-1]) if len(self.pose_times) else 0.0]
        return max(ends)

    @property
    def end(self) -> dict[str, Any] | None:
        ends = self._by_kind.get("end")
        return self.events[ends[-1]] if ends else None

    def marks(self) -> list[dict[str, Any]]:
        """The timeline's marks, in time order: `{"time_s", "kind", "label"}` with kind decision | phase |
        intervention | end."""
        out = [{"time_s": float(d["time_s"]), "kind": "decision",
                "label": f"{d.get('formula') or '?'} → {d.get('chosen') or 'none'}"} for d in self.decisions]
        phase = None
        for i in self._by_kind.get("status", []):
            e = self.events[i]
            if e.get("phase") and e["phase"] != phase:
                phase = e["phase"]
                out.append({"time_s": float(e["time_s"]), "kind": "phase",
                            "label": f"{phase}: {e.get('message') or ''}".rstrip(": ")})
        for i in self._by_kind.get("intervention", []):
            e = self.events[i]
            out.append({"time_s": float(e["time_s"]), "kind": "intervention", "label": str(e.get("message", ""))})
        if self.end is not None:
            out.append({"time_s": float(self.end["time_s"]), "kind": "end", "label": f"end: {self.end.get('reason')}"})
        return sorted(out, key=lambda m: m["time_s"])

    def coverage_curve(self, until_s: float | None = None) -> list[list[float]]:
        """[[time_s, coverage], ...] from the status snapshots (up to `until_s`)."""
        n = len(self.statuses) if until_s is None else bisect.bisect_right(self._status_times, until_s)
        curve: list[list[float]] = []
        for s in self.statuses[:n]:
            c = s.get("coverage")
            if c is not None and (not curve or curve[-1][1] != c):
                curve.append([float(s["time_s"]), float(c)])
        return curve

    def last_event(self, kind: str, until_s: float) -> dict[str, Any] | None:
        """The last event of `kind` ("status", "move", "plan", ...) at or before `until_s`."""
        return self._last(kind, until_s)

    def _last(self, kind: str, until_s: float) -> dict[str, Any] | None:
        indices = self._by_kind.get(kind, [])
        n = bisect.bisect_right([self._event_times[i] for i in indices], until_s) if indices else 0
        return self.events[indices[n - 1]] if n else None

    def frame_at(self, time_s: float) -> Frame:
        """What was known at `time_s` (clamped to the recording)."""
        t = min(max(float(time_s), 0.0), self.duration_s)
        chunks = int(np.searchsorted(self.point_times, t, side="right"))
        points = self.points[: int(self.point_ends[chunks - 1])] if chunks else self.points[:0]
        poses = int(np.searchsorted(self.pose_times, t, side="right"))
        trajectory = self.poses[:poses]
        plan = self._last("plan", t)
        frontiers = self._last("frontiers", t)
        cents = [c["centroid"] for c in (frontiers or {}).get("clusters", []) if c.get("centroid") is not None]
        boxes: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        n_events = bisect.bisect_right(self._event_times, t)
        interventions = []
        for i in self._by_kind.get("region", []):
            if i >= n_events:
                break
            region = self.events[i].get("region") or {}
            if region.get("bbox_min") is not None and region.get("bbox_max") is not None:
                lo, hi = np.asarray(region["bbox_min"], float), np.asarray(region["bbox_max"], float)
                boxes[str(region["id"])] = (lo, hi)
        for i in self._by_kind.get("intervention", []):
            if i < n_events:
                interventions.append(self.events[i])
        d = bisect.bisect_right(self._decision_times, t)
        s = bisect.bisect_right(self._status_times, t)
        g = bisect.bisect_right(self._graph_times, t)
        return Frame(
            time_s=t, points=points, trajectory=trajectory,
            position=trajectory[-1].copy() if len(trajectory) else None,
            plan=None if plan is None else np.asarray(plan.get("path", []), float).reshape(-1, 3),
            frontiers=np.asarray(cents, float).reshape(-1, 3), region_boxes=boxes,
            status=self.statuses[s - 1] if s else None, decision=self.decisions[d - 1] if d else None,
            graph=self.graphs[g - 1][1] if g else None, coverage_curve=self.coverage_curve(t),
            interventions=interventions)
