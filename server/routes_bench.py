"""/api/bench: the results stores of `explorer bench` under the console's bench folder (the data dir's
`bench/`, or `explorer serve --bench-dir`), read only: a store's Table I and missions, its figures
(the report `explorer bench report` writes, made on first request and kept in the cache until the
store changes), and one mission's coverage curve and track, for the Bench page (web/bench.html).
"""

from __future__ import annotations

import hashlib
import re
import shutil
import threading
from pathlib import Path as FsPath
from typing import Annotated

from fastapi import APIRouter, HTTPException, Path
from fastapi.responses import FileResponse
from pydantic import BaseModel

from explorer.bench.store import ResultsStore
from explorer.bench.store_report import select, table_rows, versions, write_store_report
from explorer.errors import UserError
from explorer.log import get_logger

from . import schemas
from .deps import ConsoleDep

log = get_logger(__name__)
router = APIRouter(prefix="/api/bench", tags=["bench"])
StoreName = Annotated[str, Path(pattern=schemas.NAME_PATTERN, description="a results store's folder name")]
MissionKey = Annotated[str, Path(pattern=r"^[0-9a-f]{32}$", description="a mission's key in its store")]
FigureName = Annotated[str, Path(pattern=r"^[A-Za-z0-9._-]{1,160}\.png$", description="a figure's file name")]
MAX_TRACK_POINTS = 2000  # a track is thinned to this many poses for the page
_REPORT_LOCK = threading.Lock()
_NAME = re.compile(schemas.NAME_PATTERN)


class StoreSummary(BaseModel):
    """A store in the bench folder: its missions and failures of its newest code version."""

    name: str
    missions: int
    failed: int
    code_versions: list[str]


class MissionRow(BaseModel):
    """One mission of a store. Times simulated seconds, lengths metres; None where it did not fly."""

    key: str
    scene: str
    strategy: str
    budget: str
    label: str
    seed: int
    status: str
    error: str | None = None
    coverage: float | None = None
    exploration_time_s: float | None = None
    path_length_m: float | None = None
    path_over_oracle: float | None = None
    time_over_oracle: float | None = None
    returned_home: bool | None = None
    end_reason: str | None = None


class TableRow(BaseModel):
    """Table I's row of one label (a Problem, or scene and budget) and strategy: medians over its seeds."""

    label: str
    strategy: str
    missions: int
    failed: int
    home: int
    coverage: float | None = None
    exploration_time_s: float | None = None
    volume_free_m3: float | None = None
    path_length_m: float | None = None
    planner_calls: float | None = None
    path_over_oracle: float | None = None
    time_over_oracle: float | None = None


class StoreDetail(BaseModel):
    name: str
    code_version: str
    code_versions: list[str]
    table: list[TableRow]
    missions: list[MissionRow]


class MissionDetail(BaseModel):
    """`curve`: [[time_s, coverage]]; `track`: [[time_s, x, y, z]] in metres, thinned."""

    mission: MissionRow
    curve: list[list[float]]
    track: list[list[float]]


def _mission_row(row: dict) -> MissionRow:
    return MissionRow.model_validate({k: row.get(k) for k in MissionRow.model_fields})


def bench_root(console: ConsoleDep) -> FsPath:
    return console.settings.bench_root


def _store(console: ConsoleDep, name: str) -> ResultsStore:
    store = ResultsStore(bench_root(console) / name)
    if not store.is_store():
        raise HTTPException(404, f"store: no results store {name!r} in the bench folder")
    return store


def _rows(store: ResultsStore) -> tuple[list[dict], str, list[str]]:
    try:
        rows, version = select(store)
    except UserError as exc:
        raise HTTPException(404, f"store: {exc}") from None
    return rows, version, versions(store.rows())


@router.get("/stores", response_model=list[StoreSummary], responses=schemas.error_responses(400))
def list_stores(console: ConsoleDep) -> list[StoreSummary]:
    root = bench_root(console)
    out = []
    for folder in sorted(p for p in root.iterdir() if p.is_dir()) if root.is_dir() else []:
        store = ResultsStore(folder)
        if not store.is_store() or not _NAME.match(folder.name):
            continue
        try:
            rows = select(store)[0] if store.rows() else []
        except (OSError, UserError) as exc:
            log.warning("bench store %s: %s", folder.name, exc)
            continue
        out.append(StoreSummary(name=folder.name, missions=sum(r["status"] == "ok" for r in rows),
                                failed=sum(r["status"] != "ok" for r in rows), code_versions=versions(store.rows())))
    return out


@router.get("/stores/{store}", response_model=StoreDetail, responses=schemas.error_responses(400, 404, 422))
def store_detail(store: StoreName, console: ConsoleDep) -> StoreDetail:
    rows, version, known = _rows(_store(console, store))
    rows.sort(key=lambda r: (r["label"], r["strategy"], r["seed"]))
    missions = [_mission_row(r) for r in rows]
    return StoreDetail(name=store, code_version=version, code_versions=known,
                       table=[TableRow.model_validate(t) for t in table_rows(rows)], missions=missions)


def _report_dir(console: ConsoleDep, name: str, store: ResultsStore) -> FsPath:
    """The store's report in the cache, written again when the store's files change."""
    files = sorted(store.missions_dir.glob("*.parquet")) + sorted((store.root / "oracles").glob("*.json"))
    stamp = hashlib.blake2b("|".join(f"{f.name}:{f.stat().st_mtime_ns}" for f in files).encode(),
                            digest_size=8).hexdigest()
    base = console.settings.cache_dir / "bench-reports" / name
    folder = base / stamp
    with _REPORT_LOCK:
        if not (folder / "failed.md").is_file():
            if base.is_dir():
                shutil.rmtree(base, ignore_errors=True)
            write_store_report(store, folder)
    return folder


@router.get("/stores/{store}/figures", response_model=list[str], responses=schemas.error_responses(400, 404, 422))
def figures(store: StoreName, console: ConsoleDep) -> list[str]:
    """The figures of the store's report: fig7_time.png, fig8_volume.png, then a coverage plot per row."""
    folder = _report_dir(console, store, _store(console, store))
    names = [p.name for p in folder.glob("*.png")]
    return sorted(names, key=lambda n: (not n.startswith("fig"), n))


@router.get("/stores/{store}/figures/{figure}", response_class=FileResponse,
            responses={200: {"content": {"image/png": {}}}, **schemas.error_responses(400, 404, 422)})
def figure(store: StoreName, figure: FigureName, console: ConsoleDep) -> FileResponse:
    path = _report_dir(console, store, _store(console, store)) / figure
    if not path.is_file():
        raise HTTPException(404, f"figure: the report of {store!r} has no {figure!r}")
    return FileResponse(path, media_type="image/png")


@router.get("/stores/{store}/missions/{key}", response_model=MissionDetail,
            responses=schemas.error_responses(400, 404, 422))
def mission_detail(store: StoreName, key: MissionKey, console: ConsoleDep) -> MissionDetail:
    results = _store(console, store)
    row = next((r for r in results.rows() if r["key"] == key), None)
    if row is None:
        raise HTTPException(404, f"key: no mission {key} in store {store!r}")
    curve = results.curves({key}).get(key)
    points: list[list[float]] = []
    track: list[list[float]] = []
    if curve:
        points = [[t, c] for t, c in zip(curve["curve_time_s"], curve["curve_coverage"], strict=True)]
        poses = list(zip(curve["track_t"], curve["track_x"], curve["track_y"], curve["track_z"], strict=True))
        step = max(1, -(-len(poses) // MAX_TRACK_POINTS))
        track = [list(p) for p in poses[::step]] + ([list(poses[-1])] if poses and (len(poses) - 1) % step else [])
    return MissionDetail(mission=_mission_row(row), curve=points,
                         track=track)
