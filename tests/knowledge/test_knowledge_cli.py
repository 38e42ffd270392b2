"""Smoke tests of `explorer reason`."""

from __future__ import annotations

import json

from kgraphs import make_graph

from explorer.cli import main
from explorer.knowledge import EXAMPLES_DIR, graph_to_json, write_graphml


def test_reason_on_a_saved_graph(tmp_path, capsys):
    graph = make_graph([("rgn1", "rgn2"), ("rgn1", "rgn3")], {"rgn1"}, "rgn1",
                       hazards={"rgn2": ("clear", "flammable")})
    path = tmp_path / "g.json"
    path.write_text(json.dumps(graph_to_json(graph)))
    assert main(["reason", str(path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("phi2: rgn3") and "flammable gas reported" in out
    write_graphml(graph, tmp_path / "g.graphml")
    assert main(["reason", str(tmp_path / "g.graphml"), "--home", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["formula"] == "phi4"


def test_reason_demo_with_rules_and_errors(tmp_path, capsys):
    assert main(["reason", "--demo", "20", "--battery", "20", "--rules",
                 str(EXAMPLES_DIR / "avoid_dust_low_battery.lp")]) == 0
    bad = tmp_path / "bad.lp"
    bad.write_text("ok.\nbad(\n")
    assert main(["reason", "--demo", "5", "--rules", str(bad)]) == 2
    assert "bad.lp:3" in capsys.readouterr().err
    assert main(["reason", str(tmp_path / "missing.json")]) == 2
