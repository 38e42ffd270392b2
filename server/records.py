"""Mission records in SQLite (in the data dir), so the history survives a restart.

One row per mission: its parameters, lifecycle state, end reason, metrics, final semantic graph (the
core's JSON and the console's graph view), coverage curve and the path of its event log. A mission
that was `running` when the server died is marked `interrupted` when the records are opened again, and
recovered from its event log: a line the kill cut in half is dropped, and `event_count` is set to the
events the log holds (the row is only written every few seconds, so it could say 0 of a log of 286
lines). Each call opens its own connection: the runner thread and the request threads never share one.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from explorer.log import get_logger

log = get_logger(__name__)

_SCHEMA = """
CREATE TABLE IF NOT EXISTS missions (
    id TEXT PRIMARY KEY,
    scene TEXT NOT NULL,
    strategy TEXT NOT NULL,
    preset TEXT,
    budget_s REAL,
    speed REAL,
    seed INTEGER NOT NULL,
    state TEXT NOT NULL,
    end_reason TEXT,
    error TEXT,
    created_at REAL NOT NULL,
    ended_at REAL,
    metrics_json TEXT NOT NULL DEFAULT '{}',
    status_json TEXT,
    decision_json TEXT,
    graph_json TEXT,
    graph_view_json TEXT,
    coverage_curve_json TEXT NOT NULL DEFAULT '[]',
    event_log TEXT,
    event_count INTEGER NOT NULL DEFAULT 0
);
"""

_JSON_COLUMNS = {
    "metrics_json": "metrics", "status_json": "status", "decision_json": "last_decision",
    "graph_json": "graph", "graph_view_json": "graph_view", "coverage_curve_json": "coverage_curve",
}


@dataclass
class MissionRecord:
    """One mission as stored. `coverage_curve`: [[time_s, coverage], ...]; `graph`: the core's
    SemanticGraph JSON (None until the mission ends); `graph_view`: the console's node/edge view."""

    id: str
    scene: str
    strategy: str
    preset: str | None
    budget_s: float | None
    speed: float | None
    seed: int
    state: str
    end_reason: str | None = None
    error: str | None = None
    created_at: float = field(default_factory=time.time)
    ended_at: float | None = None
    metrics: dict[str, Any] = field(default_factory=dict)
    status: dict[str, Any] | None = None
    last_decision: dict[str, Any] | None = None
    graph: dict[str, Any] | None = None
    graph_view: dict[str, Any] | None = None
    coverage_curve: list[list[float]] = field(default_factory=list)
    event_log: str | None = None
    event_count: int = 0


class Records:
    """The missions table. Thread-safe: one short-lived connection per call, writes serialised."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._write_lock = threading.Lock()
        with self._connect() as db:
            db.execute("PRAGMA journal_mode=WAL")  # readers never wait for the runner's writes
            db.executescript(_SCHEMA)
        self.interrupted_on_open = self._mark_interrupted()

    def _connect(self) -> sqlite3.Connection:
        db = sqlite3.connect(self.path, timeout=10.0)
        db.row_factory = sqlite3.Row
        db.execute("PRAGMA synchronous=NORMAL")  # with WAL: no fsync per commit, still crash-safe
        return db

    def _mark_interrupted(self) -> int:
        with self._write_lock, self._connect() as db:
            rows = db.execute("SELECT id, event_log FROM missions WHERE state='running'").fetchall()
            for row in rows:
                events = recover_event_log(Path(row["event_log"])) if row["event_log"] else 0
                db.execute(
                    "UPDATE missions SET state='interrupted', end_reason='server stopped while flying', "
                    "ended_at=COALESCE(ended_at, ?), event_count=? WHERE id=?", (time.time(), events, row["id"]))
            count = len(rows)
        if count:
            log.warning("%d mission(s) were flying when the server stopped: marked interrupted", count)
        return count

    def create(self, record: MissionRecord) -> None:
        with self._write_lock, self._connect() as db:
            db.execute(
                "INSERT INTO missions (id, scene, strategy, preset, budget_s, speed, seed, state, "
                "created_at, event_log) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (record.id, record.scene, record.strategy, record.preset, record.budget_s, record.speed,
                 record.seed, record.state, record.created_at, record.event_log))

    def update(self, mission_id: str, **values: Any) -> None:
        """Set columns by their `MissionRecord` names (JSON-valued ones are serialised here)."""
        columns: list[str] = []
        params: list[Any] = []
        reverse = {v: k for k, v in _JSON_COLUMNS.items()}
        for name, value in values.items():
            if name in reverse:
                columns.append(reverse[name])
                params.append(None if value is None else json.dumps(value))
            elif name in MissionRecord.__dataclass_fields__:
                columns.append(name)
                params.append(value)
            else:
                raise ValueError(f"unknown mission record field {name!r}")
        if not columns:
            return
        params.append(mission_id)
        with self._write_lock, self._connect() as db:
            db.execute(f"UPDATE missions SET {', '.join(c + '=?' for c in columns)} WHERE id=?", params)

    def get(self, mission_id: str) -> MissionRecord | None:
        with self._connect() as db:
            row = db.execute("SELECT * FROM missions WHERE id=?", (mission_id,)).fetchone()
        return None if row is None else _from_row(row)

    def list(self, limit: int = 100) -> list[MissionRecord]:
        """Newest first, without the heavy graph columns."""
        with self._connect() as db:
            rows = db.execute(
                "SELECT id, scene, strategy, preset, budget_s, speed, seed, state, end_reason, error, "
                "created_at, ended_at, metrics_json, coverage_curve_json, event_log, event_count "
                "FROM missions ORDER BY created_at DESC LIMIT ?", (limit,)).fetchall()
        return [_from_row(row) for row in rows]


def recover_event_log(path: Path) -> int:
    """Cut a half-written last line off the event log at `path` (a server killed mid-write leaves one)
    and return how many events (complete JSON lines) it holds; 0 when there is no log."""
    try:
        with path.open("rb+") as f:
            data = f.read()
            keep = data.rfind(b"\n") + 1  # 0 when not even the first line is complete
            if keep < len(data):
                f.truncate(keep)
                log.warning("event log %s: dropped a half-written last line (%d bytes)", path, len(data) - keep)
    except OSError:
        return 0
    count = 0
    for line in data[:keep].splitlines():
        if not line.strip():
            continue
        try:
            json.loads(line)
        except ValueError:
            continue
        count += 1
    return count


def _from_row(row: sqlite3.Row) -> MissionRecord:
    values: dict[str, Any] = {}
    for key in row.keys():  # noqa: SIM118 (sqlite3.Row is not a mapping)
        if key in _JSON_COLUMNS:
            raw = row[key]
            values[_JSON_COLUMNS[key]] = None if raw is None else json.loads(raw)
        else:
            values[key] = row[key]
    values.setdefault("metrics", {})
    values.setdefault("coverage_curve", [])
    return MissionRecord(**values)
