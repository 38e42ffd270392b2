"""Replay of a finished (or interrupted) mission from its recording (missions/<id>/mission.mcap): the
timeline (duration, marks) and the mission at a moment, shaped as the live API shapes it, so that the
page draws a replayed moment with the same code as a live one.

Reading a recording takes a second or so for a long mission; the last few are kept (`ReplayCache`), keyed
by the file's size and modification time so that a file written again is read again.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any

from explorer.knowledge import graph_from_json
from explorer.recording import RECORDING_NAME, Frame, Recording, read_recording

from . import conversions

CACHED_RECORDINGS = 3


class ReplayCache:
    """The last `size` recordings read, by mission id (thread-safe; a file changed on disk is re-read)."""

    def __init__(self, missions_dir: Path, size: int = CACHED_RECORDINGS) -> None:
        self.missions_dir = Path(missions_dir)
        self.size = size
        self._items: OrderedDict[str, tuple[tuple[int, int], Recording]] = OrderedDict()
        self._lock = threading.Lock()

    def path(self, mission_id: str) -> Path:
        return self.missions_dir / mission_id / RECORDING_NAME

    def get(self, mission_id: str) -> Recording | None:
        """The mission's recording, None when it has none (RecordingError when the file is no recording)."""
        path = self.path(mission_id)
        try:
            stat = path.stat()
        except OSError:
            return None
        key = (stat.st_size, stat.st_mtime_ns)
        with self._lock:
            cached = self._items.get(mission_id)
            if cached is not None and cached[0] == key:
                self._items.move_to_end(mission_id)
                return cached[1]
        recording = read_recording(path)
        with self._lock:
            self._items[mission_id] = (key, recording)
            self._items.move_to_end(mission_id)
            while len(self._items) > self.size:
                self._items.popitem(last=False)
        return recording


def timeline(mission_id: str, recording: Recording) -> dict[str, Any]:
    """schemas.TimelineOut as a dict."""
    end = recording.end
    return conversions.finite_json({
        "mission_id": mission_id, "duration_s": recording.duration_s, "marks": recording.marks(),
        "coverage_curve": recording.coverage_curve(), "torn": recording.torn,
        "end_reason": None if end is None else end.get("reason"),
        "interventions": [e for e in recording.events if e.get("kind") == "intervention"]})


def status_at(recording: Recording, frame: Frame) -> dict[str, Any] | None:
    """The LiveStatus at the frame's moment: the last state snapshot, with the last message and path."""
    if frame.status is None:
        return None
    status = {k: frame.status.get(k) for k in ("phase", "time_s", "position", "battery_remaining_s", "coverage",
                                                 "free_volume_m3", "current_region")}
    last_status = recording.last_event("status", frame.time_s)
    last_move = recording.last_event("move", frame.time_s)
    status["message"] = (last_status or {}).get("message") or ""
    status["path_length_m"] = None if last_move is None else last_move.get("path_length_m")
    status["time_s"] = frame.time_s
    if frame.position is not None:
        status["position"] = [float(v) for v in frame.position]
    return status


def decision_at(frame: Frame) -> dict[str, Any] | None:
    d = frame.decision
    if d is None:
        return None
    return {"time_s": float(d["time_s"]), "formula": d.get("formula") or "", "chosen": d.get("chosen"),
            "route": list(d.get("route") or []), "explanation": d.get("explanation") or {}}


def graph_at(frame: Frame, decision: dict[str, Any] | None) -> dict[str, Any]:
    """The console's graph view (GraphOut without mission_id) of the frame's semantic graph."""
    if frame.graph is None:
        return {"nodes": [], "edges": [], "robot_region": None, "decision": decision, "time_s": frame.time_s}
    return conversions.graph_view(graph_from_json(frame.graph), decision, frame.time_s)


def frame_out(mission_id: str, recording: Recording, time_s: float) -> tuple[dict[str, Any], Frame]:
    """(schemas.FrameOut as a dict, the Frame itself for the 3D view) at `time_s`."""
    frame = recording.frame_at(time_s)
    decision = decision_at(frame)
    out = {"mission_id": mission_id, "time_s": frame.time_s, "duration_s": recording.duration_s,
           "status": status_at(recording, frame), "last_decision": decision, "graph": graph_at(frame, decision),
           "coverage_curve": frame.coverage_curve, "interventions": frame.interventions,
           "points": int(len(frame.points))}
    return conversions.finite_json(out), frame
