"""Writes a mission's record to a folder: the one place the core writes files (the CLI's `--record`
and the server's downloads call it). Contents: `map.ply` (occupied voxels), `graph.json`,
`graph.graphml`, `graph.lp` (the fact base), `trajectory.csv` (t, x, y, z), `metrics.json`, and
`events.jsonl` when an event log is given. The recording itself (mission.mcap) is written while the
mission flies, by explorer.recording."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from explorer.common.jsonable import finite_json
from explorer.knowledge import graph_to_facts, graph_to_json, write_graphml


def _json(value: Any, **kwargs: Any) -> str:
    return json.dumps(finite_json(value), allow_nan=False, **kwargs)


def write_record(folder: Path, mission: Any, events: Iterable[dict[str, Any]] | None = None) -> list[Path]:
    """Write the exports of a finished (or stopped) mission; returns the files written. `events`: the
    light event log (events.jsonl, one JSON line an event, a scan's point count in place of its points),
    written only when given (the console's live stream keeps one; the recording, mission.mcap, holds
    them all anyway)."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    mission.map.export_ply(folder / "map.ply")
    written.append(folder / "map.ply")
    graph = mission.graph
    (folder / "graph.json").write_text(_json(graph_to_json(graph), indent=1))
    write_graphml(graph, folder / "graph.graphml")
    (folder / "graph.lp").write_text(graph_to_facts(graph))
    written += [folder / "graph.json", folder / "graph.graphml", folder / "graph.lp"]
    with (folder / "trajectory.csv").open("w") as f:
        f.write("t_s,x_m,y_m,z_m\n")
        for t, x, y, z in mission.trajectory:
            f.write(f"{t:.3f},{x:.3f},{y:.3f},{z:.3f}\n")
    written.append(folder / "trajectory.csv")
    if events is not None:
        with (folder / "events.jsonl").open("w") as f:
            for event in events:
                f.write(_json(event) + "\n")
        written.append(folder / "events.jsonl")
    (folder / "metrics.json").write_text(_json(mission.metrics().to_dict(), indent=2))
    written.append(folder / "metrics.json")
    return written
