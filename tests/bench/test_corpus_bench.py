"""The corpus benchmark: pacing counted from events, and a tiny corpus flown end to end."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from explorer.bench.corpus_bench import CorpusRow, Flight, flights_from_events, longest_plateau_s, pacing_count
from explorer.bench.corpus_report import summary_lines, table_markdown
from explorer.cli import main
from explorer.common.events import MapUpdateEvent, PlanEvent, StatusEvent
from explorer.common.results import Phase
from explorer.scene.loader import BUNDLED_SCENES_DIR


def test_flights_take_their_gain_from_the_map_updates() -> None:
    events = [MapUpdateEvent(0.0, free_volume_m3=10.0, occupied_volume_m3=2.0),
              PlanEvent(1.0, status="EXACT", goal=np.array([1.0, 0.0, 0.0])),
              MapUpdateEvent(2.0, free_volume_m3=30.0, occupied_volume_m3=4.0),
              PlanEvent(3.0, status="NOT_FOUND", goal=np.array([9.0, 0.0, 0.0])),
              PlanEvent(4.0, status="EXACT", goal=np.array([5.0, 0.0, 0.0])),
              MapUpdateEvent(5.0, free_volume_m3=30.2, occupied_volume_m3=4.0),
              PlanEvent(6.0, status="EXACT", goal=np.array([5.5, 0.0, 0.0])),  # a re-plan: the same flight
              MapUpdateEvent(7.0, free_volume_m3=31.0, occupied_volume_m3=4.0)]
    flights = flights_from_events(events)
    assert [f.goal for f in flights] == [(1.0, 0.0, 0.0), (5.0, 0.0, 0.0)]
    assert [round(f.gain_m3, 3) for f in flights] == [22.0, 1.0]


def test_a_flight_is_one_navigate_call_whatever_its_replans_do_to_the_goal() -> None:
    """A re-plan after a conflict may move the goal metres away (to the nearest valid state the map now
    allows): still the same flight. A new Navigate call to the old goal is a new flight, one that paces
    when it gains nothing."""
    events = [MapUpdateEvent(0.0, free_volume_m3=10.0, occupied_volume_m3=0.0),
              PlanEvent(1.0, status="EXACT", goal=np.array([1.0, 0.0, 0.0]), call_plan=1),
              MapUpdateEvent(2.0, free_volume_m3=20.0, occupied_volume_m3=0.0),
              PlanEvent(3.0, status="EXACT", goal=np.array([4.0, 0.0, 0.0]), call_plan=2),  # goal moved
              MapUpdateEvent(4.0, free_volume_m3=21.0, occupied_volume_m3=0.0),
              PlanEvent(5.0, status="INVALID_START", goal=np.array([9.0, 0.0, 0.0]), call_plan=1),
              PlanEvent(6.0, status="EXACT", goal=np.array([9.0, 0.0, 0.0]), call_plan=2),
              MapUpdateEvent(7.0, free_volume_m3=31.0, occupied_volume_m3=0.0),
              PlanEvent(8.0, status="EXACT", goal=np.array([1.2, 0.0, 0.0]), call_plan=1),
              MapUpdateEvent(9.0, free_volume_m3=31.1, occupied_volume_m3=0.0)]
    flights = flights_from_events(events)
    assert [f.goal[0] for f in flights] == [1.0, 9.0, 1.2]
    assert [round(f.gain_m3, 3) for f in flights] == [11.0, 10.0, 0.1]
    assert pacing_count(flights) == 1


def test_the_way_home_is_no_exploring_flight() -> None:
    """GoHome flies back through the waypoints of the way out, for no gain by design: its flights are
    not counted (they made 5 of the 6 pacing flights of a SubT tunnel mission)."""
    events = [MapUpdateEvent(0.0, free_volume_m3=10.0, occupied_volume_m3=2.0),
              PlanEvent(1.0, status="EXACT", goal=np.array([1.0, 0.0, 0.0])),
              MapUpdateEvent(2.0, free_volume_m3=30.0, occupied_volume_m3=4.0),
              StatusEvent(3.0, phase=Phase.RETURNING, message="going home (explored)"),
              PlanEvent(3.5, status="EXACT", goal=np.array([1.2, 0.0, 0.0])),
              MapUpdateEvent(4.0, free_volume_m3=30.0, occupied_volume_m3=4.0),
              PlanEvent(5.0, status="EXACT", goal=np.array([0.0, 0.0, 0.0]))]
    flights = flights_from_events(events)
    assert [f.goal for f in flights] == [(1.0, 0.0, 0.0)] and pacing_count(flights) == 0


def test_pacing_is_a_return_to_an_old_goal_for_nothing() -> None:
    flights = [Flight((0, 0, 0), 0, 50.0), Flight((5, 0, 0), 1, 0.1), Flight((0.5, 0, 0), 2, 0.2),
               Flight((5.2, 0.3, 0), 3, 3.0), Flight((0, 0, 0.9), 4, 0.4), Flight((20, 0, 0), 5, 0.0)]
    # the third (0.5 m from the first, 0.2 m3) and the fifth (0.9 m, 0.4 m3) pace; the fourth gained 3 m3,
    # the sixth is a new place
    assert pacing_count(flights) == 2


@pytest.mark.slow
def test_a_tiny_corpus_bench_writes_its_table(tmp_path: Path, monkeypatch, capsys) -> None:
    corpus = tmp_path / "corpus"
    built = corpus / "built" / "tiny-corridor"
    built.mkdir(parents=True)
    data = yaml.safe_load((BUNDLED_SCENES_DIR / "corridor" / "scene.yaml").read_text())
    data["name"] = "tiny-corridor"
    (built / "scene.yaml").write_text(yaml.safe_dump(data))
    (corpus / "corpus.yaml").write_text(yaml.safe_dump({"meshes": {"tiny-corridor": {
        "description": "the corridor", "source": {"repo": "example/none", "commit": "0" * 40, "licence": "CC0"},
        "build": {"kind": "mesh", "file": "corridor.ply"}}}}))
    (corpus / "splits.yaml").write_text(yaml.safe_dump({"tune": [], "report": ["tiny-corridor"]}))
    monkeypatch.setenv("EXPLORER_CORPUS", str(corpus / "corpus.yaml"))
    monkeypatch.delenv("EXPLORER_CORPUS_DIR", raising=False)
    out = tmp_path / "out"
    assert main(["bench", "--corpus", "--split", "report", "--strategies", "frontier", "--out", str(out)]) == 0
    table = (out / "corpus_table.md").read_text()
    assert "| tiny-corridor | report | frontier | 0 |" in table
    rows = list(csv.DictReader((out / "corpus_results.csv").open()))
    assert len(rows) == 1 and rows[0]["error"] == ""
    assert float(rows[0]["coverage"]) > 0.9 and rows[0]["returned_home"] == "True"
    assert int(rows[0]["hazards_entered"]) == 0 and int(rows[0]["flights"]) >= 1
    # frontier voxels stay at the portal and against the walls, but none borders unseen feasible space
    assert int(rows[0]["frontier_voxels_left"]) > 0 and int(rows[0]["frontier_voxels_reachable"]) == 0
    assert rows[0]["frontier_voxels_reachable_at_turn"] == "0" and rows[0]["explored_early"] == "False"
    shutil.rmtree(out)


def test_the_corpus_summary_gives_the_path_over_the_oracles_tour() -> None:
    rows = [CorpusRow("a", "report", "tour", coverage=0.99, end_reason="explored", returned_home=True,
                      path_over_oracle=1.2),
            CorpusRow("b", "report", "tour", coverage=0.98, end_reason="explored", returned_home=True,
                      path_over_oracle=1.8),
            CorpusRow("c", "report", "tour", coverage=0.97, end_reason="explored", returned_home=True,
                      path_over_oracle=1.4),
            CorpusRow("d", "report", "tour", coverage=0.97, end_reason="explored", returned_home=True)]
    row = summary_lines(rows)[2]
    assert row.startswith("| report | tour | 4 |") and row.endswith("| 1.40 | 1.80 |")
    assert "| 1.20 |" in table_markdown(rows) and "| - |" in table_markdown(rows)  # no oracle: a dash


def test_a_mission_row_names_the_fates_that_left_reachable_frontier() -> None:
    row = CorpusRow("a", "report", "tour", coverage=0.99, end_reason="explored", explored_early=True,
                    frontier_voxels_left=900, frontier_voxels_reachable=105, frontier_voxels_reachable_at_turn=100,
                    frontier_reachable_by_fate={"out_of_reach": 25, "no_fly": 80}, returned_home=True)
    table = table_markdown([row])
    assert "| explored (early) | 900 (105: 80 no_fly, 25 out_of_reach) | 100 | yes |" in table
    old = CorpusRow("b", "report", "tour", coverage=0.99, end_reason="explored", frontier_voxels_left=9,
                    returned_home=True)  # a store from before the turn was scored
    assert "| explored | 9 (0) | - | yes |" in table_markdown([old])


def test_the_longest_plateau_is_the_longest_stretch_without_a_coverage_gain() -> None:
    curve = [(0, 0.0), (10, 0.3), (20, 0.302), (50, 0.304), (60, 0.5), (70, 0.9), (75, 0.9), (80, 0.901)]
    assert longest_plateau_s(curve) == 40.0  # 10 s to 50 s: +0.004
    assert longest_plateau_s(curve, min_gain=0.0015) == 10.0  # 70 s to 80 s: +0.001; 10-20 s gains 0.002
    assert longest_plateau_s([(0, 0.5)]) == 0.0
    assert longest_plateau_s([(0, 0.0), (10, 0.5), (200, 0.5)]) == 0.0, "the way home after the last gain"
