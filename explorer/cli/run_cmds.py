"""`explorer run`: one mission headless, a progress line, a Table-I row."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from explorer.common.events import EndEvent, StatusEvent
from explorer.errors import UnknownNameError, UserError
from explorer.export import write_record
from explorer.mission import STRATEGIES, Mission, MissionConfig
from explorer.mission.metrics import table_header, table_row
from explorer.scene import load_scene


def register(subparsers: argparse._SubParsersAction) -> None:
    run = subparsers.add_parser("run", help="fly one exploration mission headless")
    run.add_argument("scene", help="bundled scene name or path to a scene folder / scene.yaml")
    run.add_argument("--mission", dest="preset", help="a mission preset of the scene (e.g. problem-2)")
    run.add_argument("--strategy", default="semantic", choices=STRATEGIES)
    run.add_argument("--budget", type=float, help="flight-time budget in seconds (overrides the preset)")
    run.add_argument("--seed", type=int, default=0)
    run.add_argument("--planner", default="RRTConnect", help="OMPL geometric planner name")
    run.add_argument("--think-time", type=float, help="fixed think time per decision (deterministic)")
    run.add_argument("--json", dest="json_path", help="write the metrics as JSON to this file")
    run.add_argument("--record", dest="record_dir", help="write map, graph, trajectory and events here")
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.set_defaults(handler=run_command)



def run_command(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene)
    preset = args.preset
    try:
        budget = scene.budget_for(preset, args.budget)  # --budget wins over the preset's
    except UnknownNameError as exc:
        raise UserError(f"--mission: {exc}") from None
    config = MissionConfig(strategy=args.strategy, budget_s=budget, seed=args.seed, planner=args.planner,
                           think_time_s=args.think_time)
    mission = Mission(scene, config, preset=preset)
    events: list[dict[str, Any]] = []
    last_print = 0.0
    for event in mission.run():
        if args.record_dir:
            events.append(event.to_dict())
        if args.quiet:
            continue
        now = time.monotonic()
        if isinstance(event, StatusEvent | EndEvent) or now - last_print > 0.5:
            last_print = now
            s = mission.state
            line = (f"\r[{s.phase:>10}] t={s.time_s:6.0f}s battery={s.battery_remaining_s:5.0f}s "
                    f"free={s.free_volume_m3:6.0f}m3 coverage={s.coverage:4.2f} region={s.current_region or '-':<6}")
            print(line, end="", file=sys.stderr, flush=True)
    if not args.quiet:
        print(file=sys.stderr)
    metrics = mission.metrics()
    print(table_header("Mission"))
    print(table_row(metrics, f"{scene.name}/{preset or 'custom'}/{args.strategy}"))
    print(f"end: {metrics.end_reason}; coverage {metrics.coverage:.3f}; returned home: {metrics.returned_home}; "
          f"entered hazard: {metrics.entered_hazard}; {metrics.speedup_vs_real_time:.0f}x real time")
    if args.json_path:
        Path(args.json_path).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json_path).write_text(json.dumps(metrics.to_dict(), indent=2))
    if args.record_dir:
        write_record(Path(args.record_dir), mission, events)
    return 0 if metrics.returned_home else 1
