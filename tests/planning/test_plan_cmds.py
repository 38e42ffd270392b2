"""Smoke tests of `explorer planners` and `explorer plan-bench`."""

from __future__ import annotations

import json

from explorer.cli import main


def test_planners_lists_rrtconnect(capsys):
    assert main(["planners", "--json"]) == 0
    names = json.loads(capsys.readouterr().out)
    assert names[0] == "RRTConnect" and "RRTstar" in names


def test_plan_bench_unknown_planner_is_user_error(capsys):
    assert main(["plan-bench", "--planner", "Dijkstra9000"]) == 2
    assert "unknown planner 'Dijkstra9000'" in capsys.readouterr().err


def test_plan_bench_runs_on_corridor(capsys):
    assert main(["plan-bench", "--scene", "corridor", "--queries", "3", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["success"] == 1.0 and result["planning_ms"]["median"] > 0
    assert result["validity_checks"]["per_s_callback_alone"] > 10_000
