"""The results store of `explorer bench`: every mission of every sweep in one folder.

    STORE/store.json           format, and every sweep run into it (its grammar, for `--resume`)
    STORE/missions/*.parquet   the table: one row per mission (key, metrics, status); pyarrow
    STORE/curves/*.parquet     per mission: its coverage curve and its track (t, x, y, z)
    STORE/recordings/KEY.jsonl.gz  per mission: its events, compact (scan points dropped), gzip
    STORE/oracles/*.json       each scene's oracle tour, for the reports' oracle lines and curves

A mission's key is a hash of (code version, scene, scene content, strategy, budget, seed); the code
version is the package version plus a hash of the source tree (`code_version()`), so new code flies
again and the same code never twice. Every file is written to a temporary name and renamed into
place; the mission's row is written last, so a row in the table means its curve and recording are
there, and a sweep stopped at any moment (Ctrl+C, a crash) leaves a store that `--resume` continues.
Each finished mission is one small Parquet file; `compact()` merges them into one (rows read
afterwards are the same: a key seen twice keeps its latest row).
"""

from __future__ import annotations

import contextlib
import functools
import gzip
import hashlib
import json
import os
import subprocess
import time
import uuid
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from explorer.bench.sweep import MissionJob, SweepSpec
from explorer.errors import UserError
from explorer.log import get_logger

log = get_logger(__name__)

FORMAT_VERSION = 1
_PACKAGE = Path(__file__).resolve().parents[1]
_F64, _I64, _STR, _BOOL = pa.float64(), pa.int64(), pa.string(), pa.bool_()
METRIC_COLUMNS: tuple[tuple[str, pa.DataType], ...] = (
    ("frontier_time_s", _F64), ("reasoning_time_s", _F64), ("planning_time_s", _F64), ("execution_time_s", _F64),
    ("hover_time_s", _F64), ("regions_explored", _I64), ("regions_infeasible", _I64), ("regions_discovered", _I64),
    ("volume_free_m3", _F64), ("volume_occupied_m3", _F64), ("volume_total_m3", _F64),
    ("exploration_time_s", _F64), ("coverage", _F64), ("t90_s", _F64), ("path_length_m", _F64),
    ("planner_calls", _I64), ("scans", _I64), ("returned_home", _BOOL), ("battery_left_s", _F64),
    ("entered_hazard", _BOOL), ("regions_explored_twice", _I64), ("end_reason", _STR), ("wall_time_s", _F64),
    ("sweeps", _I64), ("frontier_left_voxels", _I64), ("frontier_left", _STR), ("frontier_reachable_left", _STR),
    ("path_over_oracle", _F64), ("time_over_oracle", _F64), ("coverage_at_turn", _F64),
    ("frontier_reachable_at_turn", _I64),
    # what the corpus table reads (explorer.bench.corpus_bench)
    ("frontier_voxels_reachable", _I64), ("hazards_entered", _I64), ("flights", _I64), ("pacing_count", _I64),
    ("feasible_m3", _F64), ("explored_early", _BOOL), ("flights_json", _STR),
)
KEY_COLUMNS: tuple[tuple[str, pa.DataType], ...] = (
    ("key", _STR), ("code_version", _STR), ("git_describe", _STR), ("scene", _STR), ("scene_name", _STR),
    ("scene_hash", _STR), ("strategy", _STR), ("budget", _STR), ("budget_s", _F64), ("preset", _STR),
    ("label", _STR), ("seed", _I64), ("status", _STR), ("error", _STR), ("attempts", _I64), ("backend", _STR),
    ("worker", _STR), ("finished_at", _F64), ("task_wall_s", _F64),
)
ROW_SCHEMA = pa.schema([pa.field(n, t) for n, t in KEY_COLUMNS + METRIC_COLUMNS])
_F32_LIST = pa.list_(pa.float32())
CURVE_SCHEMA = pa.schema([("key", _STR), ("curve_time_s", pa.list_(_F64)), ("curve_coverage", pa.list_(_F64)),
                          ("track_t", _F32_LIST), ("track_x", _F32_LIST), ("track_y", _F32_LIST),
                          ("track_z", _F32_LIST)])


@functools.cache
def source_hash() -> str:
    """A hash of the code a mission's result depends on: every .py and .lp file of the package and the
    bundled scenes' scene.yaml (their paths and bytes, in sorted order)."""
    h = hashlib.blake2b(digest_size=16)
    scenes = (_PACKAGE.parent / "scenes").glob("*/scene.yaml")
    files = sorted([*_PACKAGE.rglob("*.py"), *_PACKAGE.rglob("*.lp"), *scenes])
    for path in files:
        h.update(str(path.relative_to(_PACKAGE.parent)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


@functools.cache
def code_version() -> str:
    """`VERSION+src.HASH`: the package version and the first 12 hex digits of `source_hash()`."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        package = version("mine-explorer")
    except PackageNotFoundError:
        package = "0"
    return f"{package}+src.{source_hash()[:12]}"


@functools.cache
def git_describe() -> str:
    """`git describe --always --dirty` of the checkout, or "" outside one (for people, not the key)."""
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty", "--tags"], cwd=_PACKAGE, capture_output=True,
                             text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return ""
    return out.stdout.strip() if out.returncode == 0 else ""


def mission_key(job: MissionJob, scene_hash: str, version: str | None = None) -> str:
    text = "|".join((version or code_version(), job.scene, scene_hash, job.strategy, job.budget, str(job.seed)))
    return hashlib.blake2b(text.encode(), digest_size=16).hexdigest()


def _atomic_write(path: Path, write: Any) -> None:
    """Call `write(tmp_path)` and rename the result onto `path` (a reader sees all of it or nothing)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".tmp-{uuid.uuid4().hex}{path.suffix}"
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def _table(rows: list[dict], schema: pa.Schema) -> pa.Table:
    return pa.Table.from_pylist([{f.name: r.get(f.name) for f in schema} for r in rows], schema=schema)


class ResultsStore:
    """A results store folder (see the module docstring). Only the sweep's driver writes to it."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)

    @property
    def missions_dir(self) -> Path:
        return self.root / "missions"

    # ------------------------------------------------------------------ metadata
    def meta(self) -> dict:
        path = self.root / "store.json"
        if not path.is_file():
            return {"format": FORMAT_VERSION, "sweeps": []}
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise UserError(f"{path}: not a results store ({exc})") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT_VERSION:
            raise UserError(f"{path}: a results store of another format (expected format {FORMAT_VERSION})")
        return data

    def is_store(self) -> bool:
        return (self.root / "store.json").is_file()

    def record_sweep(self, spec: SweepSpec, backend: str) -> None:
        """Note a sweep run into the store (what `--resume` goes on with)."""
        meta = self.meta()
        meta["sweeps"].append({"spec": spec.to_dict(), "backend": backend, "code_version": code_version(),
                               "started_at": time.time()})
        text = json.dumps(meta, indent=1)
        _atomic_write(self.root / "store.json", lambda p: p.write_text(text, encoding="utf-8"))

    def last_sweep(self) -> SweepSpec:
        sweeps = self.meta()["sweeps"]
        if not sweeps:
            raise UserError(f"--resume: {self.root} holds no sweep to resume")
        return SweepSpec.from_dict(sweeps[-1]["spec"])

    # ------------------------------------------------------------------ writing
    def write_mission(self, row: dict, curve: dict | None = None, recording: bytes | None = None) -> None:
        """One finished (or failed) mission: its recording and curve, then its row (the commit)."""
        key = row["key"]
        if recording is not None:
            _atomic_write(self.root / "recordings" / f"{key}.jsonl.gz", lambda p: p.write_bytes(recording))
        if curve is not None:
            table = _table([{"key": key, **curve}], CURVE_SCHEMA)
            _atomic_write(self.root / "curves" / f"m-{key}.parquet", lambda p: pq.write_table(table, p))
        table = _table([row], ROW_SCHEMA)
        _atomic_write(self.missions_dir / f"m-{key}.parquet", lambda p: pq.write_table(table, p))

    def write_oracle(self, scene: str, scene_hash: str, record: dict | None, max_speed_mps: float) -> None:
        data = {"scene": scene, "scene_hash": scene_hash, "max_speed_mps": max_speed_mps, "record": record}
        text = json.dumps(data)
        name = hashlib.blake2b(f"{scene}|{scene_hash}".encode(), digest_size=8).hexdigest()
        _atomic_write(self.root / "oracles" / f"{name}.json", lambda p: p.write_text(text, encoding="utf-8"))

    def compact(self) -> None:
        """Merge the one-mission files of the table and of the curves into one file each."""
        for folder, schema in ((self.missions_dir, ROW_SCHEMA), (self.root / "curves", CURVE_SCHEMA)):
            files = sorted(folder.glob("*.parquet")) if folder.is_dir() else []
            if len(files) < 2:
                continue
            rows = _dedupe(_read_files(files, schema).to_pylist())
            table = _table(rows, schema)
            _atomic_write(folder / f"chunk-{time.time_ns()}-{uuid.uuid4().hex[:8]}.parquet",
                          lambda p, t=table: pq.write_table(t, p))
            for f in files:
                f.unlink(missing_ok=True)

    # ------------------------------------------------------------------ reading
    def rows(self) -> list[dict]:
        """Every mission's row (a key written twice: its latest), in no particular order."""
        files = sorted(self.missions_dir.glob("*.parquet")) if self.missions_dir.is_dir() else []
        return _dedupe(_read_files(files, ROW_SCHEMA).to_pylist())

    def statuses(self) -> dict[str, str]:
        """{key: status} of every mission in the store."""
        return {r["key"]: r["status"] for r in self.rows()}

    def curves(self, keys: set[str] | None = None) -> dict[str, dict]:
        folder = self.root / "curves"
        files = sorted(folder.glob("*.parquet")) if folder.is_dir() else []
        out = {r["key"]: r for r in _read_files(files, CURVE_SCHEMA).to_pylist()}
        return out if keys is None else {k: v for k, v in out.items() if k in keys}

    def recording(self, key: str) -> list[dict]:
        path = self.root / "recordings" / f"{key}.jsonl.gz"
        if not path.is_file():
            return []
        with gzip.open(path, "rt", encoding="utf-8") as f:
            return [json.loads(line) for line in f if line.strip()]

    def oracles(self) -> dict[str, dict]:
        """{scene: {"record": ... or None, "max_speed_mps": ...}} of every scene the store has flown."""
        folder = self.root / "oracles"
        out: dict[str, dict] = {}
        for path in sorted(folder.glob("*.json")) if folder.is_dir() else []:
            with contextlib.suppress(OSError, ValueError):
                data = json.loads(path.read_text(encoding="utf-8"))
                out[data["scene"]] = data
        return out


def _read_files(files: list[Path], schema: pa.Schema) -> pa.Table:
    tables = []
    for f in files:
        try:
            tables.append(pq.read_table(f, schema=schema))
        except (OSError, pa.ArrowInvalid) as exc:  # a file another process removed while compacting
            log.warning("skipping %s: %s", f.name, exc)
    return pa.concat_tables(tables) if tables else schema.empty_table()


def _dedupe(rows: list[dict]) -> list[dict]:
    latest: dict[str, dict] = {}
    for r in rows:
        old = latest.get(r["key"])
        if old is None or (r.get("finished_at") or 0) >= (old.get("finished_at") or 0):
            latest[r["key"]] = r
    return list(latest.values())
