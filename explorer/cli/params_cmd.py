"""`explorer params [--json]`: every tuned number of a mission, by policy, with its default and what
it means (docs/parameters.md is this command's output)."""

from __future__ import annotations

import argparse
import dataclasses
import json

from explorer.mission.policy import MissionPolicy, policy_markdown


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("params", help="the mission's tuned numbers, by policy, with their defaults")
    p.add_argument("--json", action="store_true", help="print the defaults as JSON")
    p.set_defaults(handler=params_command)


def params_command(args: argparse.Namespace) -> int:
    policy = MissionPolicy()
    print(json.dumps(dataclasses.asdict(policy), indent=2) if args.json else policy_markdown(policy), end="\n"
          if args.json else "")
    return 0
