"""The mission runner: one thread that flies one mission at a time.

It pulls events from `Mission.run()`, paces them to the speed factor on the events' simulated
`time_s` (1 = real time; None = as fast as possible), records them (event log, SQLite), and fans them
out to the REST state (a `LiveMission` snapshot the routes read without touching the core), the live
stream (the snapshot's event list) and the viser scene. Abort and recall are handed to the mission
between two events. The thread yields the GIL between events so the API stays responsive, and the
heavy conversions (graph view, metrics) run here, throttled, never on the request path. A mission that
flies longer than `max_wall_s` of wall time is aborted (and cut off `ABORT_GRACE_S` later), so that no
mission, however slow its pace or its scene, holds the runner from every later start.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from explorer.common.events import DecisionEvent, EndEvent, Event, MoveEvent, StatusEvent
from explorer.knowledge import graph_to_json
from explorer.log import get_logger
from explorer.mission.config import MissionConfig
from explorer.scene.model import Scene

from . import conversions, schemas
from .feed import STATUS_PERIOD_S as FEED_STATUS_PERIOD_S
from .feed import Feed
from .records import MissionRecord, Records

log = get_logger(__name__)

STATUS_PERIOD_S = 0.1      # wall seconds between MissionState snapshots
GRAPH_PERIOD_S = 0.25      # ... between graph views (only when regions or decisions changed)
METRICS_PERIOD_S = 1.0     # ... between metrics snapshots
RECORD_PERIOD_S = 3.0      # ... between SQLite updates of a running mission
ABORT_GRACE_S = 5.0        # an aborted mission that has not ended after this is cut off
MAX_BEHIND_S = 0.5         # when the mission falls this far behind the pace, the pace is re-anchored
YIELD_PERIOD_S = 0.1       # the runner yields the GIL explicitly at most this often
MAX_WALL_S = 3600.0        # the default wall-clock limit of one mission


class EventSink(Protocol):
    """Something else that follows the mission (the viser scene)."""

    def begin(self, scene: Scene) -> None: ...
    def on_event(self, event: Event, mission: Any) -> None: ...
    def end(self, mission: Any) -> None: ...


MissionFactory = Callable[..., Any]  # (scene, config, preset=...) -> a Mission


def real_mission(scene: Scene, config: MissionConfig, preset: str | None = None) -> Any:
    from explorer.mission import Mission

    return Mission(scene, config, preset=preset)


class MissionBusy(Exception):
    def __init__(self, mission_id: str) -> None:
        super().__init__(f"mission {mission_id} is still flying; abort or recall it, or wait for it to end")
        self.mission_id = mission_id


@dataclass
class MissionRequest:
    mission_id: str
    scene_name: str
    scene: Scene
    config: MissionConfig
    preset: str | None
    speed: float | None


@dataclass
class LiveMission:
    """What the routes read about the flying mission: snapshots taken by the runner thread."""

    request: MissionRequest
    lifecycle: str = "running"
    events: list[dict[str, Any]] = field(default_factory=list)
    status: dict[str, Any] | None = None
    last_decision: dict[str, Any] | None = None
    graph_view: dict[str, Any] | None = None
    metrics: dict[str, Any] = field(default_factory=dict)
    coverage_curve: list[list[float]] = field(default_factory=list)
    end_reason: str | None = None
    error: str | None = None
    abort_requested: bool = False
    recall_requested: bool = False
    recorder: Any = None  # explorer.recording.MissionRecorder while it records
    interventions: list[tuple[str, dict[str, Any]]] = field(default_factory=list)  # asked, not yet handed over
    takes_interventions: bool | None = None  # None until the mission is built
    done: threading.Event = field(default_factory=threading.Event)
    lock: threading.Lock = field(default_factory=threading.Lock)

    @property
    def id(self) -> str:
        return self.request.mission_id

    def events_since(self, seq: int) -> list[dict[str, Any]]:
        with self.lock:
            return self.events[seq:]


def mission_summary(record: MissionRecord, live: LiveMission | None) -> dict[str, Any]:
    """A mission's MissionSummary as a dict: the record, with the live lifecycle while it flies."""
    out = {k: getattr(record, k) for k in schemas.MissionSummary.model_fields}
    if live is not None:
        out.update(state=live.lifecycle if live.done.is_set() else "running", end_reason=live.end_reason,
                   error=live.error, metrics=live.metrics)
    return out


class Pacer:
    """Holds events back until wall time catches up with simulated time / speed."""

    def __init__(self, speed: float | None) -> None:
        self.speed = speed if speed else None
        self._anchor: tuple[float, float] | None = None  # (wall, sim)

    def wait(self, sim_time_s: float, should_stop: Callable[[], bool]) -> None:
        if self.speed is None:
            return
        now = time.monotonic()
        if self._anchor is None:
            self._anchor = (now, sim_time_s)
            return
        wall0, sim0 = self._anchor
        target = wall0 + (sim_time_s - sim0) / self.speed
        if now - target > MAX_BEHIND_S:
            self._anchor = (now - (sim_time_s - sim0) / self.speed, sim0)
            return
        while not should_stop():
            remaining = target - time.monotonic()
            if remaining <= 0:
                break
            time.sleep(min(remaining, 0.05))


class MissionRunner:
    """Runs missions one at a time in a background thread."""

    def __init__(self, records: Records, missions_dir: Path, factory: MissionFactory = real_mission,
                 sinks: list[EventSink] | None = None, max_wall_s: float = MAX_WALL_S,
                 feed: Feed | None = None) -> None:
        self.records = records
        self.feed = feed or Feed()
        self.max_wall_s = float(max_wall_s)
        self.missions_dir = Path(missions_dir)
        self.factory = factory
        self.sinks = list(sinks or [])
        self._lock = threading.Lock()
        self._current: LiveMission | None = None
        self._thread: threading.Thread | None = None
        self.rules_text: str | None = None  # the console's rules in place of rules.lp (None: rules.lp)

    # -- control (called from request threads) ------------------------------------------------------

    @property
    def current(self) -> LiveMission | None:
        return self._current

    def busy(self) -> bool:
        live = self._current
        return live is not None and not live.done.is_set()

    def live(self, mission_id: str) -> LiveMission | None:
        live = self._current
        return live if live is not None and live.id == mission_id else None

    def start(self, request: MissionRequest) -> LiveMission:
        with self._lock:
            if self.busy():
                raise MissionBusy(self._current.id)  # type: ignore[union-attr]
            folder = self.missions_dir / request.mission_id
            folder.mkdir(parents=True, exist_ok=True)
            cfg = request.config
            self.records.create(MissionRecord(
                id=request.mission_id, scene=request.scene_name, strategy=cfg.strategy, preset=request.preset,
                budget_s=cfg.budget_s, speed=request.speed, seed=cfg.seed, state="running",
                event_log=str(folder / "events.jsonl")))
            live = LiveMission(request=request)
            self._current = live
            self._announce(live)
            self._thread = threading.Thread(target=self._run, args=(live,), name=f"mission-{live.id}",
                                            daemon=True)
            self._thread.start()
            return live

    def _announce(self, live: LiveMission) -> None:
        """Tell every page where the mission stands (the feed's `mission` notice)."""
        record = self.records.get(live.id)
        if record is not None:
            self.feed.publish("mission", conversions.finite_json(mission_summary(record, live)))

    def abort(self, mission_id: str) -> bool:
        """Ask the flying mission to stop now. False when that mission is not flying (idempotent)."""
        live = self.live(mission_id)
        if live is None or live.done.is_set():
            return False
        live.abort_requested = True
        return True

    def recall(self, mission_id: str) -> bool:
        """Ask the flying mission to come home now. False when it is not flying (idempotent)."""
        live = self.live(mission_id)
        if live is None or live.done.is_set():
            return False
        live.recall_requested = True
        return True

    def intervene(self, mission_id: str, action: str, details: dict[str, Any]) -> bool:
        """Hand an operator's intervention to the flying mission (taken before its next event). False
        when that mission is not flying."""
        live = self.live(mission_id)
        if live is None or live.done.is_set():
            return False
        with live.lock:
            live.interventions.append((action, dict(details)))
        return True

    def wait(self, timeout_s: float | None = None) -> bool:
        """Block until the current mission ended (tests, shutdown). True when it did."""
        live = self._current
        return True if live is None else live.done.wait(timeout_s)

    def shutdown(self, timeout_s: float = 10.0) -> None:
        live = self._current
        if live is not None and not live.done.is_set():
            live.abort_requested = True
            live.done.wait(timeout_s)

    # -- the thread ---------------------------------------------------------------------------------

    def _run(self, live: LiveMission) -> None:
        folder = self.missions_dir / live.id
        mission: Any = None
        try:
            with (folder / "events.jsonl").open("w") as event_log:
                mission = self.factory(live.request.scene, live.request.config, preset=live.request.preset)
                live.takes_interventions = hasattr(mission, "request_intervention")
                if self.rules_text is not None and hasattr(mission, "reasoner"):
                    mission.reasoner.replace_rules(self.rules_text, source="rules")
                live.recorder = self._recorder(live, mission, folder)
                for sink in self.sinks:
                    _safely(sink.begin, live.request.scene)
                self._fly(live, mission, event_log)
        except Exception as exc:
            log.exception("mission %s failed", live.id)
            live.lifecycle, live.error = "failed", f"{type(exc).__name__}: {exc}"
            live.end_reason = live.end_reason or "failed"
        finally:
            self._finish(live, mission, folder)
            mission = None  # the last reference: what it held goes before the heap is trimmed
            release_free_memory()

    @staticmethod
    def _recorder(live: LiveMission, mission: Any, folder: Path) -> Any:
        """The mission's MCAP recording (mission.mcap), or None when it cannot be opened (the mission
        flies all the same; its error says so)."""
        from explorer.recording import RECORDING_NAME, MissionRecorder

        request = live.request
        info = {"id": live.id, "scene": request.scene_name, "strategy": request.config.strategy,
                "seed": request.config.seed, "budget_s": request.config.budget_s, "preset": request.preset}
        try:
            return MissionRecorder(folder / RECORDING_NAME, info, float(getattr(mission.map, "resolution_m", 0.1)))
        except Exception as exc:
            log.exception("mission %s: the recording could not be opened", live.id)
            live.error = f"no recording: {type(exc).__name__}: {exc}"
            return None

    def _record(self, live: LiveMission, event: Event, mission: Any) -> None:
        """One event into the recording; a recording that fails stops (logged once), the mission goes on."""
        if live.recorder is None:
            return
        try:
            live.recorder.on_event(event, mission)
        except Exception as exc:
            log.exception("mission %s: recording stopped", live.id)
            live.error = live.error or f"the recording stopped: {type(exc).__name__}: {exc}"
            self._close_recording(live, None)

    @staticmethod
    def _close_recording(live: LiveMission, mission: Any) -> None:
        recorder, live.recorder = live.recorder, None
        if recorder is None:
            return
        try:
            recorder.close(mission)
        except Exception as exc:
            log.exception("mission %s: closing the recording failed", live.id)
            live.error = live.error or f"closing the recording failed: {type(exc).__name__}: {exc}"

    def _fly(self, live: LiveMission, mission: Any, event_log: Any) -> None:
        pacer = Pacer(live.request.speed)
        clocks = _Clocks()
        forwarded_abort = forwarded_recall = False
        abort_at: float | None = None
        yielded_at = time.monotonic()
        deadline = yielded_at + self.max_wall_s

        def should_stop() -> bool:
            return live.abort_requested or time.monotonic() > deadline

        for event in mission.run():
            pacer.wait(float(event.time_s), should_stop)
            event_log.write(self._handle(live, mission, event, clocks) + "\n")
            if isinstance(event, EndEvent):
                break
            if not live.abort_requested and time.monotonic() > deadline:
                log.warning("mission %s flew %.0f s of wall time: aborted", live.id, self.max_wall_s)
                live.error = f"aborted after flying {self.max_wall_s:g} s of wall time (the server's limit)"
                live.abort_requested = True
            if live.abort_requested and not forwarded_abort:
                mission.request_abort()
                forwarded_abort, abort_at = True, time.monotonic()
            if live.recall_requested and not forwarded_recall:
                mission.request_recall()
                forwarded_recall = True
            if live.interventions and live.takes_interventions:
                with live.lock:
                    asked, live.interventions = live.interventions, []
                for action, details in asked:
                    mission.request_intervention(action, details)
            if abort_at is not None and time.monotonic() - abort_at > ABORT_GRACE_S:
                log.warning("mission %s did not stop %.0f s after abort: cut off", live.id, ABORT_GRACE_S)
                live.end_reason = "aborted"
                break
            if time.monotonic() - yielded_at > YIELD_PERIOD_S:
                time.sleep(0)  # let request threads run (not after every event: on a busy machine a
                yielded_at = time.monotonic()  # sleep(0) also hands the CPU to other processes)
        if live.end_reason is None:
            live.lifecycle, live.error = "failed", "the mission ended without an end event"
            live.end_reason = "failed"

    def _handle(self, live: LiveMission, mission: Any, event: Event, clocks: _Clocks) -> str:
        """Fan one event out; returns its JSON line for the event log."""
        item = conversions.event_to_stream(event)
        item["seq"] = len(live.events)
        item, line = conversions.stream_line(item)
        with live.lock:
            live.events.append(item)
        if isinstance(event, StatusEvent):
            clocks.message = event.message or event.phase
        elif isinstance(event, MoveEvent):
            clocks.path_length_m = float(event.path_length_m)
        elif isinstance(event, DecisionEvent):
            live.last_decision = conversions.decision_to_dict(event)
            clocks.graph_dirty = True
            self.feed.publish("decision", {"id": live.id, "decision": live.last_decision})
        elif event.kind == "region":
            clocks.graph_dirty = True
        elif event.kind == "intervention":
            clocks.graph_dirty = True
            self.feed.publish("intervention", {"id": live.id, "event": conversions.finite_json(event.to_dict())})
        elif isinstance(event, EndEvent):
            live.end_reason = event.reason
            live.lifecycle = {"aborted": "aborted", "failed": "failed"}.get(event.reason, "finished")
            live.metrics = conversions.finite_json(dict(event.metrics))
        now = time.monotonic()
        final = isinstance(event, EndEvent)
        milestone = final or isinstance(event, StatusEvent | DecisionEvent)
        if milestone or now - clocks.status_at >= STATUS_PERIOD_S:
            clocks.status_at = now
            live.status = conversions.state_to_status(mission.state, clocks.message, clocks.path_length_m)
            coverage = live.status.get("coverage")
            if coverage is not None and (not live.coverage_curve or live.coverage_curve[-1][1] != coverage):
                live.coverage_curve.append([live.status["time_s"], coverage])
        if clocks.graph_dirty and (final or now - clocks.graph_at >= GRAPH_PERIOD_S):
            clocks.graph_at, clocks.graph_dirty = now, False
            live.graph_view = conversions.graph_view(mission.graph, live.last_decision, float(event.time_s))
            self.feed.publish("graph", {"id": live.id, "time_s": float(event.time_s)})
        if live.status is not None and (milestone or now - clocks.feed_at >= FEED_STATUS_PERIOD_S):
            clocks.feed_at = now
            point = live.coverage_curve[-1] if live.coverage_curve else None
            self.feed.publish("status", {"id": live.id, "status": live.status, "coverage": point})
        if not final and now - clocks.metrics_at >= METRICS_PERIOD_S:
            clocks.metrics_at = now
            live.metrics = conversions.finite_json(mission.metrics().to_dict())
        if now - clocks.record_at >= RECORD_PERIOD_S:
            clocks.record_at = now
            # what an interrupted mission keeps if the server dies now
            self.records.update(live.id, status=live.status, metrics=live.metrics,
                                last_decision=live.last_decision, graph_view=live.graph_view,
                                coverage_curve=live.coverage_curve, event_count=len(live.events))
        self._record(live, event, mission)
        for sink in self.sinks:
            _safely(sink.on_event, event, mission)
        return line

    def _finish(self, live: LiveMission, mission: Any, folder: Path) -> None:
        self._close_recording(live, mission)
        graph_json = None
        if mission is not None:
            graph_json = self._final_snapshots(live, mission, folder)
        self.records.update(
            live.id, state=live.lifecycle, end_reason=live.end_reason, error=live.error, ended_at=time.time(),
            metrics=live.metrics, status=live.status, last_decision=live.last_decision, graph=graph_json,
            graph_view=live.graph_view, coverage_curve=live.coverage_curve, event_count=len(live.events))
        if mission is not None:
            for sink in self.sinks:
                _safely(sink.end, mission)
        live.done.set()
        self._announce(live)
        log.info("mission %s %s (%s)", live.id, live.lifecycle, live.end_reason)

    def _final_snapshots(self, live: LiveMission, mission: Any, folder: Path) -> dict | None:
        graph_json = None
        try:
            live.metrics = conversions.finite_json(mission.metrics().to_dict())
            curve = [[float(t), float(c)] for t, c in mission.coverage_curve]
            if curve:
                live.coverage_curve = curve
            live.status = conversions.state_to_status(mission.state, live.status["message"] if live.status
                                                      else "", live.metrics.get("path_length_m"))
            live.graph_view = conversions.graph_view(mission.graph, live.last_decision, live.status["time_s"])
            graph_json = graph_to_json(mission.graph)
        except Exception as exc:
            log.exception("mission %s: final snapshot failed", live.id)
            live.error = live.error or f"final snapshot failed: {type(exc).__name__}: {exc}"
        try:
            from explorer.export import write_record

            write_record(folder, mission, live.events_since(0))
        except Exception as exc:
            log.exception("mission %s: writing the record failed", live.id)
            live.error = live.error or f"writing the mission record failed: {type(exc).__name__}: {exc}"
        return graph_json


@dataclass
class _Clocks:
    status_at: float = 0.0
    graph_at: float = 0.0
    metrics_at: float = 0.0
    record_at: float = field(default_factory=time.monotonic)
    feed_at: float = 0.0
    graph_dirty: bool = False
    message: str = ""
    path_length_m: float | None = None


def release_free_memory() -> None:
    """Hand the C heap's free pages back to the system (glibc's malloc_trim, about 1 ms, without the GIL;
    nothing where there is none). Why: a mission allocates and frees hundreds of MB in the runner thread
    while request threads allocate beside it; glibc keeps the freed pages in its arenas, and a
    long-running server's RSS grew with every mission (13 MB a mission on `mine` in the first dozen),
    though no Python object outlived its mission. No gc.collect() here: a full collection holds the
    GIL for 0.1-0.7 s, which every request would wait for; the mission's few hundred cyclic objects go
    at the next automatic collection."""
    trim = _malloc_trim()
    if trim is not None:
        trim(0)


@functools.cache
def _malloc_trim() -> Callable[[int], int] | None:
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
    except (OSError, AttributeError):
        return None


def _safely(fn: Callable[..., None], *args: Any) -> None:
    """A display sink must never stop a mission."""
    try:
        fn(*args)
    except Exception:
        log.exception("scene sink %s failed", getattr(fn, "__qualname__", fn))
