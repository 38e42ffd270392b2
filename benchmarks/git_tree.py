"""The source tree of a git revision under /tmp, for the benchmarks that measure an older revision
side by side with the working tree (`--before REV`).

Extracted once per commit hash and kept (numba's compiled-kernel cache lives next to the sources, so a
second run does not compile again); a child process gets it first on its PYTHONPATH.
"""

from __future__ import annotations

import subprocess
import tarfile
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def revision_tree(revision: str, owner: str) -> Path:
    """The tree of `revision` (any git revision name) under /tmp/<owner>/<commit>, extracted if missing."""
    sha = subprocess.run(["git", "rev-parse", revision], capture_output=True, text=True, check=True,
                         cwd=REPO).stdout.strip()
    root = Path(tempfile.gettempdir()) / owner / sha[:12]
    if not (root / "explorer").is_dir():
        root.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "archive", sha], capture_output=True, check=True, cwd=REPO).stdout
        tar_path = root / "tree.tar"
        tar_path.write_bytes(archive)
        with tarfile.open(tar_path) as tar:
            tar.extractall(root, filter="data")
        tar_path.unlink()
    return root
