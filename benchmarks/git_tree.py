"""The source tree of a git revision under /tmp, for the benchmarks that measure an older revision
side by side with the working tree (`--before REV`).

Extracted once per commit hash and kept (numba's compiled-kernel cache lives next to the sources, so a
second run does not compile again): `revision_tree` the whole tree, which a child process gets first
on its PYTHONPATH; `revision_packages` some subpackages, renamed so that one process imports them
beside the working tree's.
"""

from __future__ import annotations

import fnmatch
import re
import subprocess
import sys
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


def revision_packages(revision: str, owner: str, parts: tuple[str, ...]) -> str:
    """Parts of explorer/ at `revision`, importable in this process beside the working tree's: each part
    is a subpackage ("mapping") or a module, a glob allowed ("planning/validity.py", "mapping/region*.py").
    What exists of them at `revision` is copied under /tmp/<owner>/<commit>/ as the package
    `<owner>_<commit>`, the imports of one copied module or package by another rewritten to the copies
    (imports of anything else of explorer/ load the working tree's). Returns the package's name, e.g.
    `bench_regions_b47eb24abcde`: `<name>.mapping.voxel_map` is then the copy of
    explorer/mapping/voxel_map.py. Kept between runs, so numba's cache of its kernels is."""
    sha = subprocess.run(["git", "rev-parse", revision], capture_output=True, text=True, check=True,
                         cwd=REPO).stdout.strip()
    name = f"{owner}_{sha[:12]}"
    top = Path(tempfile.gettempdir()) / owner / sha[:12] / name
    files = subprocess.run(["git", "ls-tree", "-r", "--name-only", sha, "explorer/"], capture_output=True,
                           text=True, check=True, cwd=REPO).stdout.split()
    packages = [p for p in parts if not p.endswith(".py")]
    wanted = [f for f in files if f.endswith(".py") and (
        any(f.startswith(f"explorer/{p}/") for p in packages)
        or any(fnmatch.fnmatchcase(f, f"explorer/{p}") for p in parts if p.endswith(".py")))]
    dotted = {Path(f).with_suffix("").as_posix().replace("/", ".").removeprefix("explorer.") for f in wanted}
    dotted |= {p.replace("/", ".") for p in packages if any(f.startswith(f"explorer/{p}/") for f in wanted)}
    dotted = {d.removesuffix(".__init__") for d in dotted}
    pattern = re.compile(r"\bexplorer\.(" + "|".join(re.escape(d) for d in sorted(dotted, key=len, reverse=True))
                         + r")\b")
    for path in wanted:
        src = subprocess.run(["git", "show", f"{sha}:{path}"], capture_output=True, text=True, check=True,
                             cwd=REPO).stdout
        src = pattern.sub(lambda m: f"{name}.{m.group(1)}", src)
        target = top / Path(path).relative_to("explorer")
        target.parent.mkdir(parents=True, exist_ok=True)
        if not target.exists() or target.read_text() != src:
            target.write_text(src)
    for folder in (top, *(p for p in top.rglob("*") if p.is_dir() and p.name != "__pycache__")):
        if not (folder / "__init__.py").exists():
            (folder / "__init__.py").write_text("")
    if str(top.parent) not in sys.path:
        sys.path.insert(0, str(top.parent))
    return name
