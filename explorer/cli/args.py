"""What every command line shares: a parser whose errors are one line, argument types that refuse a
bad value while the arguments are read (before a mission flies or a scene is meshed), and JSON
output that is always JSON.

Why at parse time: `explorer run corridor --seed -1` used to print a numpy traceback after the mission
had started, and `--record /proc/x` one after the whole mission had flown. A type here raises
`argparse.ArgumentTypeError`, which the parser prints as one line, `explorer: error: argument --seed:
... (see explorer run --help)`, and exit status 2. Output paths are checked by trying to write next to
them (a probe file created and removed at once); nothing is created that was not asked for, folders
above an output least of all.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

from explorer.common.jsonable import finite_json


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line (argparse prints the whole usage first)."""

    def error(self, message: str) -> NoReturn:
        print(f"explorer: error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def int_in(low: int, high: int) -> Callable[[str], int]:
    """An integer from `low` to `high`."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text[:40]!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected an integer from {low} to {high}, got {text[:40]}")
        return value

    return parse


def number_in(low: float, high: float, *, above: bool = False, unit: str = "") -> Callable[[str], float]:
    """A finite number from `low` (excluded when `above`) to `high`; `unit` (" of seconds") is said in
    the message."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text[:40]!r}") from None
        low_ok = value > low if above else value >= low
        if not (math.isfinite(value) and low_ok and value <= high):
            op = ">" if above else ">="
            raise argparse.ArgumentTypeError(f"expected a finite number{unit} {op} {low:g} and <= {high:g}, "
                                             f"got {text[:40]}")
        return value

    return parse


def _probe(folder: Path, what: str) -> None:
    """Refuse `folder` unless a file can be created in it (root passes every permission check, so only
    trying tells a read-only or virtual file system such as /proc)."""
    try:
        with tempfile.TemporaryFile(dir=folder, prefix=".explorer-probe-"):
            pass
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"cannot write {what} in {folder} ({exc.strerror or exc})") from None


def output_file(text: str) -> Path:
    """A file to write: its folder must exist and be writable; it must not be a folder."""
    path = Path(text).expanduser()
    if not text:
        raise argparse.ArgumentTypeError("expected a file name")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{path} is a folder, not a file")
    parent = path.parent
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"folder {parent} does not exist (it is not created)")
    _probe(parent, path.name)
    return path


def output_folder(text: str) -> Path:
    """A folder to write files into: an existing writable folder, or a new one whose parent exists and
    is writable (the folder itself is made when the files are written)."""
    path = Path(text).expanduser()
    if not text:
        raise argparse.ArgumentTypeError("expected a folder name")
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{path} is a file, not a folder")
    if path.is_dir():
        _probe(path, "files")
        return path
    if not path.parent.is_dir():
        raise argparse.ArgumentTypeError(f"folder {path.parent} does not exist (it is not created)")
    _probe(path.parent, path.name)
    return path


def output_tree(text: str) -> Path:
    """A folder that may be made with its parents (`explorer bench --out out/bench`): not a file, and
    writable in its nearest existing ancestor."""
    path = Path(text).expanduser()
    if not text:
        raise argparse.ArgumentTypeError("expected a folder name")
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{path} is a file, not a folder")
    ancestor = path
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise argparse.ArgumentTypeError(f"{ancestor} is a file, not a folder")
    _probe(ancestor, str(path))
    return path


def dumps(value: Any, **kwargs: Any) -> str:
    """JSON text of `value` with NaN and infinities as null: `json.dumps` writes `Infinity`, which is
    not JSON, and a `--budget` or a metric can be infinite."""
    return json.dumps(finite_json(value), allow_nan=False, **kwargs)


def write_json(path: Path, value: Any) -> None:
    """Write `value` as JSON to `path` (checked by `output_file`), via a temporary file renamed into place."""
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        tmp.write_text(dumps(value, indent=2) + "\n")
        tmp.replace(path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        from explorer.errors import UserError

        raise UserError(f"cannot write {path}: {exc.strerror or exc}") from None
