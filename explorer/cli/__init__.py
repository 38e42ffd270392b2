"""The `explorer` command line: a thin shell over the core.

Each command group lives in its own module with a `register(subparsers)` function that adds its
sub-commands; a sub-command's handler takes the parsed arguments and returns an exit code. Other
packages add command groups through the `explorer.commands` entry point group: the server provides
`explorer serve` so, and the core never imports it. Errors the user can cause (a bad scene file, a
wrong argument) are `UserError`s: printed as one clear line, exit 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Iterator, Sequence
from importlib.metadata import entry_points
from types import ModuleType

from explorer.cli.args import OneLineParser
from explorer.errors import UserError

COMMAND_MODULES = (
    "explorer.cli.scene_cmds",
    "explorer.cli.scan_cmd",
    "explorer.cli.map_cmds",
    "explorer.cli.plan_cmds",
    "explorer.cli.reason_cmds",
    "explorer.cli.run_cmds",
    "explorer.cli.bench_cmds",
    "explorer.cli.params_cmd",
)
PLUGIN_GROUP = "explorer.commands"


def command_modules() -> Iterator[ModuleType]:
    """The core's command groups, then those other installed packages provide."""
    for name in COMMAND_MODULES:
        yield importlib.import_module(name)
    for entry in sorted(entry_points(group=PLUGIN_GROUP), key=lambda e: e.name):
        yield entry.load()


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="explorer", description="Mine Explorer: autonomous drone exploration of confined spaces."
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in command_modules():
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # a usage error (already printed, one line) or --help
        return exc.code if isinstance(exc.code, int) else 2
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s"
    )
    if not getattr(args, "handler", None):
        parser.print_help()
        return 2
    try:
        return int(args.handler(args) or 0)
    except UserError as exc:
        print(f"explorer: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("explorer: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `explorer scenes --json | head`: the reader went away; say nothing more
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
