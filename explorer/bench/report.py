"""Writes a benchmark's results: `table.md` (Table I, one block per strategy, and the strategies side by
side), `results.csv`, `coverage_curves.csv`, and PNG plots like the paper's Figures 7 (time per
problem) and 8 (volume per problem), plus coverage curves.

Every mission is measured against its scene's full-knowledge oracle (`explorer.oracle`): Table I's
`Path / oracle` and `Time / oracle` columns, and the oracle's own coverage curve (coverage reached
along its tour at the drone's max speed) drawn into each coverage plot and written to
`oracle_curves.csv`."""

from __future__ import annotations

import csv
import re
import statistics
from collections import defaultdict
from pathlib import Path

from explorer.mission.config import STRATEGIES
from explorer.mission.metrics import Metrics, table_header, table_row
from explorer.oracle import OracleTour

CSV_FIELDS = ("scene", "preset", "strategy", "seed", "frontier_time_s", "reasoning_time_s", "planning_time_s",
              "execution_time_s", "regions_explored", "regions_infeasible", "regions_discovered",
              "volume_free_m3", "volume_occupied_m3", "volume_total_m3", "exploration_time_s", "coverage",
              "t90_s", "path_length_m", "planner_calls", "returned_home", "battery_left_s", "entered_hazard",
              "regions_explored_twice", "end_reason", "wall_time_s", "path_over_oracle", "time_over_oracle")


def _strategy_rank(strategy: str) -> int:
    """Strategies in the registry's order (the paper's first), any other after them."""
    return STRATEGIES.index(strategy) if strategy in STRATEGIES else len(STRATEGIES)


def _median_metrics(group: list[Metrics]) -> Metrics:
    """A Metrics whose numeric fields are the medians over the seeds of one problem and strategy."""
    first = group[0]
    out = Metrics(scene=first.scene, strategy=first.strategy, preset=first.preset, budget_s=first.budget_s)
    for name in CSV_FIELDS[4:]:
        values = [getattr(m, name) for m in group]
        if name == "end_reason":
            out.end_reason = ",".join(sorted(set(values)))
        elif isinstance(values[0], bool):
            setattr(out, name, all(values))
        elif values[0] is None or any(v is None for v in values):
            setattr(out, name, None)
        else:
            med = statistics.median(values)
            setattr(out, name, type(values[0])(med) if isinstance(values[0], int) else med)
    out.coverage_curve = first.coverage_curve
    return out


def summarise(results: list[Metrics]) -> dict[tuple[str, str], Metrics]:
    groups: dict[tuple[str, str], list[Metrics]] = defaultdict(list)
    for m in results:
        groups[(m.strategy, m.preset or "")].append(m)
    return {key: _median_metrics(group) for key, group in groups.items()}


def _ratio(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def oracle_lines(oracles: dict[str, OracleTour | None]) -> list[str]:
    """One Markdown line per scene: the oracle's tour that the ratios divide by."""
    lines = []
    for scene, tour in sorted(oracles.items()):
        if tour is None:
            lines.append(f"- {scene}: no oracle tour (home sees the coverage goal, or no feasible space)")
        else:
            lines.append(f"- {scene}: {tour.tour_m:.1f} m, {tour.time_s:.1f} s at {tour.max_speed_mps:g} m/s, "
                         f"{tour.n_viewpoints} viewpoints, coverage {tour.coverage:.3f}")
    return lines


def table_markdown(results: list[Metrics], oracles: dict[str, OracleTour | None] | None = None) -> str:
    summary = summarise(results)
    strategies = sorted({k[0] for k in summary}, key=_strategy_rank)
    problems = sorted({k[1] for k in summary})
    seeds = max((m.seed for m in results), default=0) + 1
    lines = ["# Table I, reproduced", "",
             f"Medians over {seeds} seed(s). Times are simulated seconds; the clock counts the drone's "
             "thinking (frontier, reasoning, planning) as the paper's exploration time does. "
             "Path / oracle and Time / oracle: the flown path and the exploration time over the "
             "full-knowledge oracle's tour of the scene and its time at max speed (docs/oracle.md).", ""]
    if oracles:
        lines += ["Oracle tours:", "", *oracle_lines(oracles), ""]
    for strategy in strategies:
        lines += [f"## {strategy}", "", table_header("Problem")]
        lines += [table_row(summary[(strategy, p)], p) for p in problems if (strategy, p) in summary]
        lines.append("")
    lines += ["## Side by side", "", "| Problem | " + " | ".join(
        f"{s} free m3 | {s} time s | {s} planner calls | {s} coverage | {s} path / oracle | {s} time / oracle"
        for s in strategies) + " |",
        "|---|" + "---|" * (6 * len(strategies))]
    for p in problems:
        cells = [p]
        for s in strategies:
            m = summary.get((s, p))
            cells += ([f"{m.volume_free_m3:.0f}", f"{m.exploration_time_s:.0f}", str(m.planner_calls),
                       f"{m.coverage:.2f}", _ratio(m.path_over_oracle), _ratio(m.time_over_oracle)]
                      if m else ["-"] * 6)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_csv(path: Path, results: list[Metrics]) -> None:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        writer.writeheader()
        for m in results:
            row = m.to_dict()
            writer.writerow({k: row[k] for k in CSV_FIELDS})


def write_curves_csv(path: Path, results: list[Metrics]) -> None:
    """Every mission's coverage curve, one row per sample: the raw data behind the coverage plots."""
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(("scene", "preset", "strategy", "seed", "time_s", "coverage"))
        for m in results:
            for t, c in m.coverage_curve:
                writer.writerow((m.scene, m.preset or "", m.strategy, m.seed, f"{t:.2f}", f"{c:.4f}"))


def median_curve(curves: list[list[tuple[float, float]]], step_s: float = 1.0) -> tuple[list[float], list[float]]:
    """The median over missions of coverage against time, on a grid of `step_s` up to the longest
    mission; a mission that has ended counts with its final coverage (it is home, nothing changes)."""
    import numpy as np

    curves = [c for c in curves if c]
    if not curves:
        return [], []
    end = max(c[-1][0] for c in curves)
    grid = np.arange(0.0, end + step_s, step_s)
    sampled = [np.interp(grid, [t for t, _ in c], [v for _, v in c]) for c in curves]
    return grid.tolist(), np.median(np.stack(sampled), axis=0).tolist()


def write_plots(out: Path, results: list[Metrics], oracles: dict[str, OracleTour | None] | None = None) -> None:
    """Figures 7 and 8 (median time and volume per problem and strategy, whiskers from the least to the
    most over the seeds) and one coverage plot per problem (every seed thin, their median bold, and the
    oracle's curve of the problem's scene dashed, when `oracles` has it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    summary = summarise(results)
    strategies = sorted({k[0] for k in summary}, key=_strategy_rank)
    problems = sorted({k[1] for k in summary})
    seeds = len({m.seed for m in results})
    colours = {s: f"C{i}" for i, s in enumerate(strategies)}
    width = 0.8 / max(1, len(strategies))
    for key, title, name in (("exploration_time_s", "Exploration time (s)", "fig7_time.png"),
                             ("volume_free_m3", "Explored free volume (m3)", "fig8_volume.png")):
        fig, ax = plt.subplots(figsize=(7, 4))
        for i, s in enumerate(strategies):
            runs = [[getattr(m, key) for m in results if m.strategy == s and (m.preset or "") == p] for p in problems]
            values = [statistics.median(r) if r else 0 for r in runs]
            low = [v - min(r) if r else 0 for v, r in zip(values, runs, strict=True)]
            high = [max(r) - v if r else 0 for v, r in zip(values, runs, strict=True)]
            ax.bar([j + i * width for j in range(len(problems))], values, width, label=s, color=colours[s],
                   yerr=[low, high], capsize=3, error_kw={"elinewidth": 0.8, "alpha": 0.7})
        ax.set_xticks([j + width * (len(strategies) - 1) / 2 for j in range(len(problems))], problems)
        ax.set_ylabel(title)
        ax.set_title(f"median over {seeds} seed(s), whiskers: least to most", fontsize=9)
        ax.legend()
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
    for p in problems:
        fig, ax = plt.subplots(figsize=(7, 4))
        draw_coverage(ax, results, p, colours, oracles)
        fig.tight_layout()
        fig.savefig(out / coverage_plot_name(p), dpi=110)
        plt.close(fig)


def coverage_plot_name(problem: str) -> str:
    """The coverage plot's file name of a Problem or a sweep's row label (`corpus:gen-small-101 0.4`)."""
    return "coverage_" + re.sub(r"[^A-Za-z0-9._-]+", "_", problem) + ".png"


def draw_coverage(ax, results: list[Metrics], problem: str, colours: dict[str, str],
                  oracles: dict[str, OracleTour | None] | None = None) -> None:
    """Coverage against simulated time for one problem on the matplotlib axes `ax`: every mission thin,
    each strategy's median bold, and the oracle's curve of the problem's scene dashed (a step at each of
    its viewpoints, flown at the drone's max speed)."""
    for s, colour in colours.items():
        curves = [m.coverage_curve for m in results if m.strategy == s and (m.preset or "") == problem]
        for curve in curves:
            if curve:
                t, c = zip(*curve, strict=True)
                ax.plot(t, c, color=colour, alpha=0.2, linewidth=0.8)
        grid, med = median_curve(curves)
        if grid:
            ax.plot(grid, med, color=colour, linewidth=2.0, label=f"{s} (median of {len(curves)})")
    for scene in sorted({m.scene for m in results if (m.preset or "") == problem}):
        tour = (oracles or {}).get(scene)
        if tour is not None:
            t, c = zip(*tour.coverage_curve(), strict=True)
            ax.step(t, c, where="post", color="black", linestyle="--", linewidth=1.5,
                    label=f"oracle ({tour.tour_m:.0f} m tour at {tour.max_speed_mps:g} m/s)")
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel("coverage of feasible free space")
    ax.set_title(f"{problem}: every seed (thin) and their median (bold)")
    ax.set_ylim(0, 1.02)
    ax.legend()
    ax.grid(alpha=0.3)


def write_oracle_curves_csv(path: Path, oracles: dict[str, OracleTour | None]) -> None:
    """Each scene's oracle curve, one row per step: the dashed curve of the coverage plots."""
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(("scene", "distance_m", "time_s", "coverage"))
        for scene, tour in sorted(oracles.items()):
            if tour is None:
                continue
            for (d, _), (t, c) in zip(tour.curve_m, tour.coverage_curve(), strict=True):
                writer.writerow((scene, f"{d:.2f}", f"{t:.2f}", f"{c:.4f}"))


def write_bench_outputs(out: Path, results: list[Metrics], oracles: dict[str, OracleTour | None] | None = None
                        ) -> None:
    """All of the benchmark's files in `out`; `oracles` maps a scene name to its oracle tour."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.md").write_text(table_markdown(results, oracles))
    write_csv(out / "results.csv", results)
    write_curves_csv(out / "coverage_curves.csv", results)
    if oracles:
        write_oracle_curves_csv(out / "oracle_curves.csv", oracles)
    write_plots(out, results, oracles)
