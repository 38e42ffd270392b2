"""`explorer map-bench`: smoke test of the real command (tiny flight) and its user errors."""

from __future__ import annotations

import json

import pytest

from explorer.cli import main


def test_map_bench_json(capsys):
    assert main(["map-bench", "--json", "--scans", "2", "--repeats", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("points", "ours_points_per_s", "octomap_points_per_s", "speedup", "agreement",
                "frontier_update_ms", "frontier_full_ms"):
        assert key in out
    assert out["points"] > 30000 and out["scans"] == 2
    assert out["agreement"] > 0.95
    assert out["frontier_sets_equal"] is True


@pytest.mark.parametrize("argv", [["--scans", "1"], ["--repeats", "0"], ["--resolution", "5"]])
def test_map_bench_user_errors(argv, capsys):
    assert main(["map-bench", *argv]) == 2
    assert "explorer: error:" in capsys.readouterr().err
