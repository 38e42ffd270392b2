"""`explorer run` and `explorer bench` from the command line (in-process)."""

import csv
import json

from explorer.cli import main
from explorer.recording import read_recording


def test_run_writes_metrics_and_a_record(tmp_path, capsys):
    out = tmp_path / "m.json"
    rec = tmp_path / "rec"
    code = main(["run", "corridor", "--budget", "30", "--think-time", "0.05", "--json", str(out),
                 "--record", str(rec), "--quiet"])
    assert code == 0
    printed = capsys.readouterr().out
    assert "| Mission |" in printed and "corridor/custom/tour" in printed  # tour: the default strategy
    metrics = json.loads(out.read_text())
    for key in ("frontier_time_s", "planning_time_s", "execution_time_s", "regions_explored", "regions_infeasible",
                "regions_discovered", "volume_free_m3", "volume_occupied_m3", "volume_total_m3",
                "exploration_time_s", "coverage", "t90_s", "path_length_m", "planner_calls", "returned_home",
                "battery_left_s", "entered_hazard", "wall_time_s", "coverage_curve"):
        assert key in metrics
    assert metrics["returned_home"] is True
    for name in ("mission.mcap", "map.ply", "graph.json", "graph.graphml", "graph.lp", "trajectory.csv"):
        assert (rec / name).stat().st_size > 0
    assert not (rec / "events.jsonl").exists()  # the recording holds the events
    rows = list(csv.reader((rec / "trajectory.csv").open()))
    assert rows[0] == ["t_s", "x_m", "y_m", "z_m"] and len(rows) > 10
    recording = read_recording(rec / "mission.mcap")
    kinds = {event["kind"] for event in recording.events}
    assert {"scan", "map_update", "plan", "move", "status", "end"} <= kinds and recording.decisions
    assert not recording.torn and recording.info["scene"] == "corridor"


def test_run_rejects_an_unknown_preset(capsys):
    assert main(["run", "corridor", "--mission", "nope"]) == 2
    assert "--mission" in capsys.readouterr().err


def test_bench_writes_table_csv_and_plots(tmp_path, monkeypatch):
    import explorer.bench.sweep as bench

    monkeypatch.setattr(bench, "PROBLEMS", (("corridor", "unlimited"),))
    code = main(["bench", "--out", str(tmp_path), "--strategies", "semantic,nearest"])
    assert code == 0
    table = (tmp_path / "table.md").read_text()
    assert "## semantic" in table and "## nearest" in table and "Side by side" in table
    assert "| Path / oracle | Time / oracle |" in table and "semantic path / oracle" in table
    assert "- corridor: " in table  # the oracle tour the ratios divide by
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert {r["strategy"] for r in rows} == {"semantic", "nearest"}
    assert all(float(r["path_over_oracle"]) > 0 and float(r["time_over_oracle"]) > 0 for r in rows)
    oracle = list(csv.DictReader((tmp_path / "oracle_curves.csv").open()))
    assert {r["scene"] for r in oracle} == {"corridor"} and float(oracle[-1]["coverage"]) >= 0.99
    assert (tmp_path / "fig7_time.png").stat().st_size > 0 and (tmp_path / "fig8_volume.png").stat().st_size > 0
    assert (tmp_path / "coverage_unlimited.png").stat().st_size > 0
    curves = list(csv.DictReader((tmp_path / "coverage_curves.csv").open()))
    assert {r["strategy"] for r in curves} == {"semantic", "nearest"}
    per_mission = [[float(r["coverage"]) for r in curves if r["strategy"] == s] for s in ("semantic", "nearest")]
    assert all(c == sorted(c) or max(c) - c[-1] < 0.05 for c in per_mission)  # coverage grows over a mission
    final = {r["strategy"]: float(r["coverage"]) for r in rows}
    assert all(abs(c[-1] - final[s]) < 0.02 for c, s in zip(per_mission, ("semantic", "nearest"), strict=True))


def test_the_median_curve_holds_an_ended_mission_at_its_final_coverage():
    from explorer.bench.report import median_curve

    grid, med = median_curve([[(0.0, 0.0), (10.0, 1.0)], [(0.0, 0.0), (4.0, 0.4)], [(0.0, 0.0), (10.0, 0.5)]],
                             step_s=2.0)
    assert grid == [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
    assert med[0] == 0.0 and med[2] == 0.4 and med[-1] == 0.5  # the short mission stays at 0.4
    assert median_curve([]) == ([], [])


def test_the_coverage_plot_draws_the_oracles_curve():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from explorer.bench.report import draw_coverage, table_markdown
    from explorer.mission.metrics import Metrics
    from explorer.oracle import compute_oracle
    from explorer.scene import load_scene

    tour = compute_oracle(load_scene("corridor"))
    flown = Metrics(scene="corridor", strategy="nearest", preset="unlimited", coverage_curve=[(0.0, 0.5), (20.0, 0.99)],
                    path_length_m=18.0, exploration_time_s=20.0, path_over_oracle=18.0 / tour.tour_m,
                    time_over_oracle=20.0 / tour.time_s)
    fig, ax = plt.subplots()
    draw_coverage(ax, [flown], "unlimited", {"nearest": "C0"}, {"corridor": tour})
    labels = ax.get_legend_handles_labels()[1]
    plt.close(fig)
    assert any(label.startswith("oracle (") for label in labels) and any("nearest" in x for x in labels)
    oracle_line = next(line for line in ax.get_lines() if line.get_linestyle() == "--")
    assert oracle_line.get_xdata()[-1] == tour.time_s and oracle_line.get_ydata()[-1] == tour.coverage
    table = table_markdown([flown], {"corridor": tour})
    assert f"| {18.0 / tour.tour_m:.2f} | {20.0 / tour.time_s:.2f} |" in table


def test_the_bench_report_takes_every_strategy(tmp_path):
    """`explorer bench` flies every strategy by default; its report must order them all (it failed on
    `tour` after the missions had flown)."""
    import matplotlib

    matplotlib.use("Agg")
    from explorer.bench.report import write_bench_outputs
    from explorer.mission import STRATEGIES
    from explorer.mission.metrics import Metrics

    results = [Metrics(scene="corridor", strategy=s, preset="unlimited", seed=0, coverage=0.9,
                       coverage_curve=[(0.0, 0.1), (20.0, 0.9)], path_length_m=20.0, exploration_time_s=20.0)
               for s in reversed(STRATEGIES)]
    write_bench_outputs(tmp_path, results, {})
    table = (tmp_path / "table.md").read_text()
    assert all(f"| {s} |" in table or f" {s} " in table for s in STRATEGIES)
    assert (tmp_path / "results.csv").read_text().count("\n") == len(STRATEGIES) + 1
