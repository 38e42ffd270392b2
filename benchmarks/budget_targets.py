"""The tour reasoner's budget targets from a results store: at each budget (a fraction of the oracle's
time), does `tour` explore at least 1.2 times the volume of `frontier`, and at least that of `nearest`?

    explorer bench --scenes corpus:gen-small-103,... --strategies tour,frontier,nearest \
        --budgets 0.4,0.6,0.8 --seeds 0-0 --out STORE
    python benchmarks/budget_targets.py STORE [--out FILE.md]

Volumes of one scene compare as its coverages do (the same feasible space). Prints, and with --out
writes, a Markdown table: one row per scene and budget, then how many rows meet each target, and how
many missions came home and entered a hazard.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

from explorer.bench.store import ResultsStore

STRATEGIES = ("tour", "frontier", "nearest")


def budget_rows(store: ResultsStore) -> list[str]:
    """The Markdown lines of the comparison."""
    missions = [r for r in store.rows() if r["budget"] != "none" and r["status"] == "ok"]
    by: dict[tuple, dict[str, dict]] = defaultdict(dict)
    for r in missions:
        by[(r["scene_name"], r["budget"], r["seed"])][r["strategy"]] = r
    lines = ["| scene | budget (of the oracle's time) | seed | tour | frontier | nearest | tour >= 1.2 frontier | "
             "tour >= nearest |", "|---|---|---|---|---|---|---|---|"]
    problems = over_frontier = over_nearest = 0
    for (scene, budget, seed), group in sorted(by.items()):
        if not all(s in group for s in STRATEGIES):
            continue
        tour, frontier, nearest = (group[s]["coverage"] for s in STRATEGIES)
        a, b = tour >= 1.2 * frontier, tour >= nearest
        problems, over_frontier, over_nearest = problems + 1, over_frontier + a, over_nearest + b
        lines.append(f"| {scene} | {budget} | {seed} | {tour:.3f} | {frontier:.3f} | {nearest:.3f} | "
                     f"{'yes' if a else 'no'} | {'yes' if b else 'no'} |")
    home = sum(bool(r["returned_home"]) for r in missions)
    hazards = sum(bool(r["hazards_entered"]) or bool(r["entered_hazard"]) for r in missions)
    lines += ["", f"{problems} scene-budgets: `tour` explored at least 1.2x `frontier`'s volume in {over_frontier}, "
              f"at least `nearest`'s in {over_nearest} (target: 80 % each). {home} of {len(missions)} missions "
              f"came home; {hazards} entered a hazard."]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("store", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="write the table here too (Markdown)")
    args = parser.parse_args()
    lines = budget_rows(ResultsStore(args.store))
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
