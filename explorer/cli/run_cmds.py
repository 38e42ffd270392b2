"""`explorer run`: one mission headless, a progress line, a Table-I row."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from explorer.cli.args import int_in, number_in, output_file, output_folder, write_json
from explorer.common.events import EndEvent, StatusEvent
from explorer.errors import UnknownNameError, UserError
from explorer.export import write_record
from explorer.mission import DEFAULT_STRATEGY, STRATEGIES, Mission, MissionConfig
from explorer.mission.config import MAX_BUDGET_S, MAX_SEED
from explorer.mission.metrics import table_header, table_row
from explorer.scene import load_scene


def register(subparsers: argparse._SubParsersAction) -> None:
    run = subparsers.add_parser("run", help="fly one exploration mission headless")
    run.add_argument("scene", help="bundled scene name or path to a scene folder / scene.yaml")
    run.add_argument("--mission", dest="preset", help="a mission preset of the scene (e.g. problem-2)")
    run.add_argument("--strategy", default=DEFAULT_STRATEGY, choices=STRATEGIES,
                     help=f"how the drone chooses where to go (default {DEFAULT_STRATEGY}; semantic is the paper's)")
    run.add_argument("--budget", type=number_in(0, MAX_BUDGET_S, above=True, unit=" of seconds"),
                     help="flight-time budget in seconds (overrides the preset)")
    run.add_argument("--seed", type=int_in(0, MAX_SEED), default=0)
    run.add_argument("--planner", default="RRTConnect", help="OMPL geometric planner name")
    run.add_argument("--think-time", type=number_in(0, 60, unit=" of seconds"),
                     help="fixed think time per decision (deterministic)")
    run.add_argument("--json", dest="json_path", type=output_file, help="write the metrics as JSON to this file")
    run.add_argument("--record", dest="record_dir", type=output_folder,
                     help="record the mission into this folder: mission.mcap (opens in Foxglove; the console "
                          "replays it) and the exports map.ply, graph.graphml, graph.json, graph.lp, trajectory.csv, "
                          "metrics.json")
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.set_defaults(handler=run_command)



def run_command(args: argparse.Namespace) -> int:
    from explorer.planning import planner_class

    planner_class(args.planner)  # an unknown planner is an error now, not after the first decision
    scene = load_scene(args.scene)
    preset = args.preset
    try:
        budget = scene.budget_for(preset, args.budget)  # --budget wins over the preset's
    except UnknownNameError as exc:
        raise UserError(f"--mission: {exc}") from None
    config = MissionConfig(strategy=args.strategy, budget_s=budget, seed=args.seed, planner=args.planner,
                           think_time_s=args.think_time)
    mission = Mission(scene, config, preset=preset)
    recorder = _recorder(args, scene.name, config, preset, mission) if args.record_dir else None
    last_print = 0.0
    for event in mission.run():
        if recorder is not None:
            recorder.on_event(event, mission)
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
        write_json(args.json_path, metrics.to_dict())
    if recorder is not None:
        recorder.close(mission)
        try:
            write_record(Path(args.record_dir), mission)
        except OSError as exc:
            raise UserError(f"--record: cannot write {args.record_dir}: {exc.strerror or exc}") from None
    return 0 if metrics.returned_home else 1


def _recorder(args: argparse.Namespace, scene_name: str, config: MissionConfig, preset: str | None,
              mission: Mission) -> Any:
    """The mission's recording, `--record`/mission.mcap."""
    from explorer.recording import RECORDING_NAME, MissionRecorder

    info = {"scene": scene_name, "strategy": config.strategy, "seed": config.seed, "budget_s": config.budget_s,
            "preset": preset}
    try:
        return MissionRecorder(Path(args.record_dir) / RECORDING_NAME, info, mission.map.resolution_m)
    except OSError as exc:
        raise UserError(f"--record: cannot write {args.record_dir}: {exc.strerror or exc}") from None
