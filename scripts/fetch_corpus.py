"""Fetch the corpus's public meshes and build their scene folders (docs/corpus.md).

    python scripts/fetch_corpus.py                  # every mesh scene of scenes/corpus/corpus.yaml
    python scripts/fetch_corpus.py lava-tube-indian # some of them
    python scripts/fetch_corpus.py --git osrf/subt=/path/to/subt/.git   # read a local clone instead

Files are downloaded at the commit the catalogue pins (or read from a clone with that commit) and the
scenes are written under scenes/corpus/built/ (or EXPLORER_CORPUS_DIR).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from explorer.errors import UserError
from explorer.scene.corpus_build import build_corpus


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("names", nargs="*", help="corpus mesh scenes to build (default: all)")
    parser.add_argument("--git", action="append", default=[], metavar="OWNER/NAME=DIR",
                        help="read that repository from a local git clone instead of downloading")
    args = parser.parse_args(argv)
    try:
        git_dirs = {}
        for item in args.git:
            repo, sep, folder = item.partition("=")
            if not sep or not folder:
                raise UserError(f"--git: expected OWNER/NAME=DIR, got {item!r}")
            git_dirs[repo] = Path(folder)
        for name, result in build_corpus(args.names or None, git_dirs).items():
            for warning in result.warnings:
                print(f"  warning: {warning}", file=sys.stderr)
            leak = result.leak_message()
            if leak:
                print(f"  note: {leak}", file=sys.stderr)
            print(f"built {name}: {result.scene_yaml}, start {[round(float(v), 2) for v in result.start]}")
    except UserError as exc:
        print(f"fetch_corpus: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
