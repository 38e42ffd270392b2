"""Reports made from a results store alone (`explorer bench report STORE`): Table I (`table.md`),
Figures 7-8 and the coverage plots, `results.csv`, `coverage_curves.csv`, the oracle curves, and the
corpus table for the missions flown on corpus scenes without a budget (`corpus_table.md`).

Only the missions of one code version are reported together (the newest in the store, unless asked
for another): Table I medians over two versions of the code would mix two programs. A row of Table I
is a Problem of the preset, or a scene and budget of a sweep (`mine 0.4`). Failed missions are listed
in `failed.md` and left out of the medians.
"""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from explorer.bench.corpus_bench import CorpusRow, longest_plateau_s
from explorer.bench.store import ResultsStore
from explorer.common.jsonable import finite_json
from explorer.errors import UserError
from explorer.mission.metrics import Metrics
from explorer.oracle import OracleTour

_METRIC_FIELDS = ("frontier_time_s", "reasoning_time_s", "planning_time_s", "execution_time_s", "hover_time_s",
                  "regions_explored", "regions_infeasible", "regions_discovered", "volume_free_m3",
                  "volume_occupied_m3", "volume_total_m3", "exploration_time_s", "coverage", "t90_s",
                  "path_length_m", "planner_calls", "scans", "returned_home", "battery_left_s", "entered_hazard",
                  "regions_explored_twice", "end_reason", "wall_time_s", "sweeps", "frontier_left_voxels",
                  "path_over_oracle", "time_over_oracle")


@dataclass
class StoreReport:
    """What was written: the files, and the counts reported on."""

    files: list[Path]
    missions: int
    failed: int
    code_version: str


def versions(rows: list[dict]) -> list[str]:
    """The store's code versions, the one flown last first."""
    latest: dict[str, float] = defaultdict(float)
    for r in rows:
        latest[r["code_version"]] = max(latest[r["code_version"]], r.get("finished_at") or 0.0)
    return sorted(latest, key=lambda v: -latest[v])


def to_metrics(row: dict, curve: dict | None) -> Metrics:
    """A stored row as the Metrics the Table I writers take; `preset` carries the row's label (its
    Problem, or scene and budget), `scene` the scene as the sweep named it."""
    m = Metrics(scene=row["scene"], strategy=row["strategy"], preset=row["label"], budget_s=row["budget_s"],
                seed=int(row["seed"]))
    for name in _METRIC_FIELDS:
        value = row.get(name)
        if value is not None or name in ("t90_s", "path_over_oracle", "time_over_oracle"):
            setattr(m, name, value)
    m.frontier_left = json.loads(row.get("frontier_left") or "{}")
    if curve:
        m.coverage_curve = list(zip(curve["curve_time_s"], curve["curve_coverage"], strict=True))
    return m


def to_corpus_row(row: dict, split: str, curve: dict | None = None) -> CorpusRow:
    name = row["scene"].split(":", 1)[-1]
    if row["status"] != "ok":
        return CorpusRow(scene=name, split=split, strategy=row["strategy"], seed=int(row["seed"]), error=row["error"])
    return CorpusRow(scene=name, split=split, strategy=row["strategy"], seed=int(row["seed"]), coverage=row["coverage"],
                     end_reason=row["end_reason"], explored_early=bool(row["explored_early"]),
                     frontier_voxels_left=int(row["frontier_left_voxels"]),
                     frontier_voxels_reachable=int(row["frontier_voxels_reachable"]),
                     frontier_voxels_reachable_at_turn=row.get("frontier_reachable_at_turn"),
                     frontier_reachable_by_fate=json.loads(row.get("frontier_reachable_left") or "{}"),
                     returned_home=bool(row["returned_home"]), hazards_entered=int(row["hazards_entered"]),
                     entered_infeasible=bool(row["entered_hazard"]), path_length_m=row["path_length_m"],
                     exploration_time_s=row["exploration_time_s"], battery_left_s=row["battery_left_s"],
                     flights=int(row["flights"]), pacing_count=int(row["pacing_count"]),
                     feasible_m3=row["feasible_m3"], wall_time_s=row["wall_time_s"],
                     path_over_oracle=finite_json(row.get("path_over_oracle")),
                     longest_plateau_s=None if not curve else longest_plateau_s(
                         zip(curve["curve_time_s"], curve["curve_coverage"], strict=True)),
                     extra={"flights": json.loads(row.get("flights_json") or "[]")})


def oracle_tours(store: ResultsStore) -> dict[str, OracleTour | None]:
    """Each scene's oracle tour as the store kept it, by scene (as the sweep named it)."""
    out: dict[str, OracleTour | None] = {}
    for scene, data in store.oracles().items():
        record = data.get("record")
        out[scene] = None if record is None else OracleTour.from_record(record, float(data["max_speed_mps"]))
    return out


def _splits() -> dict[str, str]:
    from explorer.scene.corpus import load_splits

    try:
        return {name: split for split, names in load_splits().items() for name in names}
    except UserError:
        return {}


def select(store: ResultsStore, version: str | None = None) -> tuple[list[dict], str]:
    """The rows of `version` (default: the newest in the store) and that version."""
    rows = store.rows()
    if not rows:
        raise UserError(f"{store.root}: the store holds no missions")
    known = versions(rows)
    version = version or known[0]
    if version not in known:
        raise UserError(f"--code-version: {version!r} is not in the store; it holds {', '.join(known)}")
    return [r for r in rows if r["code_version"] == version], version


def write_store_report(store: ResultsStore, out: Path | None = None, version: str | None = None) -> StoreReport:
    """Write every report of `store` (see the module docstring) into `out` (default: the store)."""
    from explorer.bench.corpus_report import write_corpus_outputs
    from explorer.bench.report import write_bench_outputs

    if not store.is_store():
        raise UserError(f"{store.root}: not a results store (no store.json); run `explorer bench --out {store.root}`")
    rows, version = select(store, version)
    out = Path(out or store.root)
    order = {"semantic": 0, "frontier": 1, "nearest": 2, "tour": 3}
    rows.sort(key=lambda r: (r["label"], order.get(r["strategy"], 9), r["seed"]))
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    curves = store.curves({r["key"] for r in ok})
    metrics = [to_metrics(r, curves.get(r["key"])) for r in ok]
    oracles = {scene: tour for scene, tour in oracle_tours(store).items() if scene in {r["scene"] for r in rows}}
    files: list[Path] = []
    if metrics:
        write_bench_outputs(out, metrics, oracles)
        files += [out / "table.md", out / "results.csv", out / "coverage_curves.csv"]
        files += sorted(out.glob("fig*.png")) + sorted(out.glob("coverage_*.png"))
    corpus = [r for r in rows if r["scene"].startswith("corpus:") and r["budget"] == "none"]
    if corpus:
        splits = _splits()
        corpus_rows = [to_corpus_row(r, splits.get(r["scene"][7:], "-"), curves.get(r["key"])) for r in corpus]
        table, results = write_corpus_outputs(out, corpus_rows)
        files += [table, results]
    out.mkdir(parents=True, exist_ok=True)
    lines = [f"# Failed missions ({len(failed)})", "", f"Code version {version}.", ""]
    lines += [f"- {r['scene']} / {r['strategy']} / {r['budget']} / seed {r['seed']}: {r['error']} "
              f"(after {r['attempts']} attempts)" for r in failed]
    (out / "failed.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    files.append(out / "failed.md")
    return StoreReport(files, len(ok), len(failed), version)


TABLE_FIELDS = ("coverage", "exploration_time_s", "volume_free_m3", "path_length_m", "planner_calls",
                "path_over_oracle", "time_over_oracle")


def table_rows(rows: list[dict]) -> list[dict]:
    """Table I as data, one dict per (label, strategy): `missions` flown, `failed`, `home` (how many
    came home) and the median of each of TABLE_FIELDS over the missions that flew (None when none did,
    or when a mission has no value, as a scene without an oracle tour has no ratio)."""
    import statistics

    groups: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for r in rows:
        groups[(r["label"], r["strategy"])].append(r)
    order = {"semantic": 0, "frontier": 1, "nearest": 2, "tour": 3}
    out = []
    for (label, strategy), group in sorted(groups.items(), key=lambda kv: (kv[0][0], order.get(kv[0][1], 9))):
        ok = [r for r in group if r["status"] == "ok"]
        entry: dict = {"label": label, "strategy": strategy, "missions": len(ok), "failed": len(group) - len(ok),
                       "home": sum(bool(r["returned_home"]) for r in ok)}
        for name in TABLE_FIELDS:
            values = [r[name] for r in ok]
            entry[name] = statistics.median(values) if values and all(v is not None for v in values) else None
        out.append(entry)
    return out
