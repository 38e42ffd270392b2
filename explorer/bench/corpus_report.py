"""Writes the corpus benchmark's results: `corpus_table.md` (a summary per split and strategy, then one
row per mission), `corpus_results.csv` (the fields of every row) and `corpus_flights.json` (every
mission's flights: goal, time, known volume gained; pacing can be recounted from it)."""

from __future__ import annotations

import csv
import json
import statistics
from pathlib import Path

from explorer.bench.corpus_bench import CorpusRow
from explorer.mission.metrics import EARLY_COVERAGE

CSV_FIELDS = ("scene", "split", "strategy", "seed", "coverage", "end_reason", "explored_early",
              "frontier_voxels_left", "frontier_voxels_reachable", "frontier_voxels_reachable_at_turn",
              "returned_home", "hazards_entered",
              "entered_infeasible", "path_length_m", "exploration_time_s", "battery_left_s", "flights",
              "pacing_count", "feasible_m3", "wall_time_s", "path_over_oracle", "longest_plateau_s", "error")
_HEADER = ("| scene | split | strategy | seed | coverage | end | frontier left (reachable) | reachable at turn | "
           "home | hazards | path m | path / oracle | time s | longest plateau s | pacing | flights |")


def _row_md(r: CorpusRow) -> str:
    if r.error:
        return f"| {r.scene} | {r.split} | {r.strategy} | {r.seed} | - | error: {r.error} |" + " - |" * 10
    end = r.end_reason + (" (early)" if r.explored_early else "")
    hazards = str(r.hazards_entered) + (" +infeasible" if r.entered_infeasible else "")
    return (f"| {r.scene} | {r.split} | {r.strategy} | {r.seed} | {r.coverage:.3f} | {end} | {r.frontier_voxels_left} "
            f"({_reachable(r)}) | {_optional(r.frontier_voxels_reachable_at_turn, 'd')} | "
            f"{'yes' if r.returned_home else 'NO'} | {hazards} | "
            f"{r.path_length_m:.0f} | {_optional(r.path_over_oracle)} | {r.exploration_time_s:.0f} | "
            f"{_optional(r.longest_plateau_s, '.0f')} | {r.pacing_count} | "
            f"{r.flights} |")


def _reachable(r: CorpusRow) -> str:
    """The reachable frontier left, with the fates that left it when the store has them ("105: 80
    no_fly, 25 out_of_reach")."""
    fates = sorted(r.frontier_reachable_by_fate.items(), key=lambda kv: -kv[1])
    by_fate = ", ".join(f"{n} {fate}" for fate, n in fates)
    return f"{r.frontier_voxels_reachable}: {by_fate}" if by_fate else str(r.frontier_voxels_reachable)


def _optional(value: float | int | None, spec: str = ".2f") -> str:
    """A measure that a mission may lack (no oracle, no curve): a dash then."""
    return "-" if value is None else format(value, spec)


def summary_lines(rows: list[CorpusRow]) -> list[str]:
    """Per split and strategy: missions, median and least coverage, how many reached 0.95, ended home,
    ended `explored` early, entered a hazard, the pacing flights in all, and the median and largest path
    over the oracle's tour."""
    lines = ["| split | strategy | missions | median coverage | least | >= 0.95 | home | explored early | "
             "hazard entered | pacing (sum) | path / oracle: median | most |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    keys = sorted({(r.split, r.strategy) for r in rows if not r.error})
    for split, strategy in keys:
        group = [r for r in rows if r.split == split and r.strategy == strategy and not r.error]
        cov = [r.coverage for r in group]
        ratios = [r.path_over_oracle for r in group if r.path_over_oracle is not None]
        lines.append(f"| {split} | {strategy} | {len(group)} | {statistics.median(cov):.3f} | {min(cov):.3f} | "
                     f"{sum(c >= EARLY_COVERAGE for c in cov)} | {sum(r.returned_home for r in group)} | "
                     f"{sum(r.explored_early for r in group)} | "
                     f"{sum(r.hazards_entered > 0 or r.entered_infeasible for r in group)} | "
                     f"{sum(r.pacing_count for r in group)} | {_optional(_median(ratios))} | "
                     f"{_optional(max(ratios, default=None))} |")
    return lines


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def table_markdown(rows: list[CorpusRow], title: str = "Corpus benchmark") -> str:
    lines = [f"# {title}", "",
             "No budget: each mission runs until its strategy ends it or the battery does. Coverage is of "
             "the feasible space (what the drone's sphere can reach with its planner's clearance, swept, "
             "outside blocking hazards). Frontier left: frontier voxels of the drone's own map at the end, "
             "and in brackets how many of them border unknown feasible space by ground truth (frontier the "
             "drone could have flown to and looked into), with the fates that left them (why the drone did "
             "not take them). Reachable at turn: the same count when exploring ended and the drone turned "
             "home, before the way home saw more (a dash where the store predates it). `(early)`: ended "
             f"`explored` although, when it turned home, coverage was below {EARLY_COVERAGE} or reachable "
             "frontier was left. Pacing: flights whose goal lies within 1 m of an earlier flight's goal and "
             "that gained under 0.5 m3 of known volume (re-plans towards the goal under way belong to its "
             "flight; the way home is not counted). Path / oracle: the flown path over the full-knowledge "
             "oracle's tour of the scene (docs/oracle.md). Longest plateau: the longest stretch of the "
             "mission over which coverage rose by less than 0.005.",
             "", "## Summary", "", *summary_lines(rows), "", "## Missions", "", _HEADER,
             "|" + "---|" * (_HEADER.count("|") - 1)]
    lines += [_row_md(r) for r in rows]
    return "\n".join(lines) + "\n"


def write_corpus_outputs(out: Path, rows: list[CorpusRow]) -> tuple[Path, Path]:
    """Write `corpus_table.md` and `corpus_results.csv` under `out`; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    table, results = out / "corpus_table.md", out / "corpus_results.csv"
    table.write_text(table_markdown(rows), encoding="utf-8")
    with results.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        writer.writeheader()
        for r in rows:
            d = r.to_dict()
            writer.writerow({k: (f"{d[k]:.4f}" if isinstance(d[k], float) else d[k]) for k in CSV_FIELDS})
    flights = {f"{r.scene}/{r.strategy}/seed{r.seed}": r.extra.get("flights", []) for r in rows}
    (out / "corpus_flights.json").write_text(json.dumps(flights), encoding="utf-8")
    return table, results
