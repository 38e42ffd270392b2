"""Oracle tours kept on disk between processes, as ground truth is (`explorer.sim.truth_cache`): a tour
costs seconds for `mine` and a minute or two for a 1 km mine, and every mission's metrics need it.

Why it is safe: the file name is a hash of the caller's key (the scene's ground-truth key, its sensor
and the oracle's parameters) and of the code the tour depends on: the sources of this package, of the
sensor's ray directions and cast, the ground truth's code version and the OR-Tools version. A missing,
unreadable or foreign file is ignored and the tour computed again; a cache that cannot be written costs
only the recomputation. The tour is stored as JSON (a few kB); its time is not stored (it is the
tour's length over the scene's max speed, applied on loading).

Where: `$EXPLORER_CACHE_DIR/oracle` when that variable is set, else `~/.cache/mine-explorer/oracle`.
"""

from __future__ import annotations

import json
from pathlib import Path

import ortools

from explorer.common import disk_cache
from explorer.log import get_logger
from explorer.sim import truth_cache

log = get_logger(__name__)

FORMAT_VERSION = 1
MAX_FILES = 64
_PACKAGE = Path(__file__).parent
_SIM = _PACKAGE.parent / "sim"


def cache_dir() -> Path:
    """The folder of the oracle files (not created here): beside the ground-truth folder."""
    return truth_cache.cache_dir().parent / "oracle"


def code_version() -> str:
    """Hash of the code an oracle tour depends on."""
    header = f"format {FORMAT_VERSION} ortools {ortools.__version__} truth {truth_cache.code_version()}"
    return disk_cache.code_hash(header, [*sorted(_PACKAGE.glob("*.py")), _SIM / "sensor.py", _SIM / "embree_cast.py"])


def cache_path(key: str) -> Path:
    return cache_dir() / disk_cache.entry_name("oracle", key, code_version(), ".json")


def load(key: str) -> dict | None:
    """The stored record for `key` (as `store` got it), or None when there is no valid file."""
    path = cache_path(key)
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(data, dict) or data.get("key") != key or data.get("format") != FORMAT_VERSION:
            log.warning("ignoring oracle cache %s: written for another scene", path)
            return None
        record = data["record"]
        return record if isinstance(record, dict) else None
    except (OSError, ValueError, KeyError) as exc:
        log.warning("ignoring unreadable oracle cache %s: %s", path, exc)
        return None


def store(key: str, record: dict) -> None:
    """Write `record` (JSON values) for `key`, atomically; failures are only logged."""
    path = cache_path(key)
    text = json.dumps({"key": key, "format": FORMAT_VERSION, "record": record})
    if disk_cache.write_atomically(path, lambda tmp: tmp.write_text(text, encoding="utf-8")):
        prune(path.parent)


def prune(folder: Path, keep: int = MAX_FILES) -> int:
    """Delete all but the `keep` most recently written oracle files in `folder`; how many went."""
    return disk_cache.keep_newest(folder, "oracle-*.json", keep)
