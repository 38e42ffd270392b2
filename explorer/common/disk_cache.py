"""The folder the on-disk caches share (meshes of procedural networks, ground-truth grids, and whatever
a shell keeps next to them), its size cap, and eviction of the least recently used files.

Why one folder with one cap: every scene a user loads leaves a mesh and a ground truth of up to tens of
MB behind, and a server that accepts scenes from anyone must not fill its disk. Each cache writes its
files atomically (a temporary file renamed into place) and calls `evict()` after a write; a hit
refreshes the file's time (`touch`), so eviction removes the files not used for longest.

Where: the folder `configure()` set (the console sets its data dir's `cache/`), else
`$EXPLORER_CACHE_DIR`, else `~/.cache/mine-explorer`. The cap: `configure()`'s, else
`DEFAULT_MAX_BYTES`. A cache that cannot be written costs only the recomputation.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import threading
import time
from collections.abc import Callable
from pathlib import Path

from explorer.log import get_logger

log = get_logger(__name__)

DEFAULT_MAX_BYTES = 2 * 1024**3
TMP_MAX_AGE_S = 3600.0  # a temporary file older than this was left by a process that died mid-write

_lock = threading.Lock()
_root: Path | None = None
_max_bytes: int = DEFAULT_MAX_BYTES


def configure(root: Path | None, max_bytes: int = DEFAULT_MAX_BYTES) -> None:
    """Keep the caches in `root` (None: back to the environment's default), at most `max_bytes` in all."""
    global _root, _max_bytes
    if max_bytes <= 0:
        raise ValueError(f"max_bytes: expected > 0, got {max_bytes}")
    with _lock:
        _root = None if root is None else Path(root)
        _max_bytes = int(max_bytes)


def cache_root() -> Path:
    """The folder of every cache (not created here)."""
    if _root is not None:
        return _root
    env = os.environ.get("EXPLORER_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "mine-explorer"


def max_bytes() -> int:
    return _max_bytes


def touch(path: Path) -> None:
    """Mark `path` as just used (eviction keeps recently used files)."""
    with contextlib.suppress(OSError):
        os.utime(path)


def _files(root: Path) -> list[tuple[float, int, Path]]:
    """(mtime, bytes, path) of every file under `root`; files removed meanwhile are skipped."""
    out = []
    for dirpath, _, names in os.walk(root):
        for name in names:
            path = Path(dirpath) / name
            with contextlib.suppress(OSError):
                st = path.stat()
                out.append((st.st_mtime, st.st_size, path))
    return out


def used_bytes(root: Path | None = None) -> int:
    """Bytes the files under `root` (default: the cache root) take."""
    folder = cache_root() if root is None else root
    return sum(size for _, size, _ in _files(folder)) if folder.is_dir() else 0


def evict(root: Path | None = None, limit_bytes: int | None = None) -> int:
    """Delete the least recently used files under `root` (default: the cache root) until the rest fit in
    `limit_bytes` (default: the configured cap), and temporary files a dead writer left; returns how
    many files were deleted."""
    folder = cache_root() if root is None else root
    limit = _max_bytes if limit_bytes is None else limit_bytes
    if not folder.is_dir():
        return 0
    files = _files(folder)
    now = time.time()
    removed = 0
    kept = []
    for mtime, size, path in files:
        if ".tmp" in path.name:  # being written (kept), or left by a writer that died (deleted)
            if now - mtime > TMP_MAX_AGE_S:
                with contextlib.suppress(OSError):
                    path.unlink()
                    removed += 1
            continue
        kept.append((mtime, size, path))
    total = sum(size for _, size, _ in kept)
    for _, size, path in sorted(kept):
        if total <= limit:
            break
        with contextlib.suppress(OSError):
            path.unlink()
            removed += 1
            total -= size
    if removed:
        log.debug("cache %s: evicted %d files, %d bytes left", folder, removed, total)
    return removed


def code_hash(header: str, sources: list[Path]) -> str:
    """A short hash of `header` (format and library versions) and the bytes of `sources`: what a cache
    entry was computed by, so that changed code never reads an old entry (a missing file counts by its
    name)."""
    h = hashlib.blake2b(digest_size=12)
    h.update(header.encode())
    for src in sources:
        try:
            h.update(src.read_bytes())
        except OSError:
            h.update(f"missing {src.name}".encode())
    return h.hexdigest()


def entry_name(prefix: str, key: str, version: str, suffix: str) -> str:
    """The file name of the entry for `key` computed by code `version` (see `code_hash`)."""
    return f"{prefix}-{hashlib.blake2b(f'{key} {version}'.encode(), digest_size=16).hexdigest()}{suffix}"


def write_atomically(path: Path, write: Callable[[Path], object], tmp_suffix: str = ".tmp") -> bool:
    """Write an entry through `write(tmp)` into a temporary file beside `path`, then rename it into
    place, so that a reader never sees half a file; False (the temporary file gone, the reason logged)
    when the disk refuses. `tmp_suffix`: for writers that insist on their own extension (numpy's
    ".npz")."""
    tmp = path.with_name(f"{path.stem}.{os.getpid()}{tmp_suffix}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write(tmp)
        tmp.replace(path)
    except OSError as exc:
        log.debug("cache entry %s not written (%s)", path.name, exc)
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        return False
    return True


def keep_newest(folder: Path, pattern: str, keep: int) -> int:
    """Delete all but the `keep` most recently written files of `folder` matching `pattern` (each code
    change or scene edit leaves an entry behind); returns how many went. Files another process
    removes meanwhile are skipped."""
    files = []
    for f in folder.glob(pattern):
        with contextlib.suppress(OSError):
            files.append((f.stat().st_mtime, f))
    files.sort(key=lambda mf: mf[0], reverse=True)
    removed = 0
    for _, f in files[keep:]:
        with contextlib.suppress(OSError):
            f.unlink()
            removed += 1
    return removed
