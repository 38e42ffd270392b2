"""Print the README's Table I summary from an `explorer bench` results.csv: per problem and strategy,
medians over the seeds (and min-max where seeds differ), so that the README shows what was measured.

    .venv/bin/python benchmarks/readme_table.py benchmarks/results/results.csv
"""

from __future__ import annotations

import csv
import statistics
import sys
from collections import Counter, defaultdict
from pathlib import Path

STRATEGIES = ("semantic", "frontier", "nearest")


def budget_label(scene: str, preset: str) -> str:
    """"unlimited" or "165 s": the preset's budget as the scene file gives it."""
    from explorer.scene import load_scene  # the scenes are the one source of the budgets

    budget = load_scene(scene).missions[preset].budget_s
    loops = "loops, " if scene == "mine-loops" else ""
    return f"{loops}unlimited" if budget is None else f"{budget:g} s"


def _f(row: dict[str, str], key: str) -> float:
    value = row.get(key, "")
    return float(value) if value not in ("", "None", "nan") else float("nan")


def _median_range(values: list[float], fmt: str) -> str:
    finite = [v for v in values if v == v]
    if not finite:
        return "-"
    med = statistics.median(finite)
    text = format(med, fmt)
    if len(finite) > 1 and min(finite) != max(finite):
        text += f" ({format(min(finite), fmt)}-{format(max(finite), fmt)})"
    if len(finite) < len(values):
        text += f" [{len(values) - len(finite)} none]"
    return text


def table(rows: list[dict[str, str]]) -> str:
    groups: dict[tuple[str, str], list[dict[str, str]]] = defaultdict(list)
    for r in rows:
        groups[(r["preset"], r["strategy"])].append(r)
    out = ["| problem | strategy | seeds | coverage | t90 (s) | planner calls | time (s) | end | home | entered a "
           "hazard | regions explored twice | speed vs real time | thinking share |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for preset in sorted({p for p, _ in groups}):
        for i, strategy in enumerate(s for s in STRATEGIES if (preset, s) in groups):
            g = groups[(preset, strategy)]
            speed = [_f(r, "exploration_time_s") / _f(r, "wall_time_s") for r in g]
            think = [100 * (_f(r, "frontier_time_s") + _f(r, "reasoning_time_s") + _f(r, "planning_time_s"))
                     / _f(r, "exploration_time_s") for r in g]
            ends = Counter(r["end_reason"] for r in g)
            label = f"{preset.split('-')[1]} ({budget_label(g[0]['scene'], preset)})" if i == 0 else ""
            out.append("| " + " | ".join([
                label, strategy, str(len(g)),
                _median_range([_f(r, "coverage") for r in g], ".2f"),
                _median_range([_f(r, "t90_s") for r in g], ".0f"),
                _median_range([_f(r, "planner_calls") for r in g], ".0f"),
                _median_range([_f(r, "exploration_time_s") for r in g], ".0f"),
                ", ".join(f"{k} x{v}" if len(ends) > 1 else k for k, v in ends.most_common()),
                "all" if all(r["returned_home"] == "True" for r in g) else
                f"{sum(r['returned_home'] == 'True' for r in g)}/{len(g)}",
                "no" if not any(r["entered_hazard"] == "True" for r in g) else
                f"{sum(r['entered_hazard'] == 'True' for r in g)}/{len(g)}",
                _median_range([_f(r, "regions_explored_twice") for r in g], ".0f"),
                _median_range(speed, ".1f") + "x",
                _median_range(think, ".1f") + " %",
            ]) + " |")
    return "\n".join(out)


def main(argv: list[str]) -> int:
    path = Path(argv[0] if argv else "benchmarks/results/results.csv")
    with path.open(newline="") as fh:
        print(table(list(csv.DictReader(fh))))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
