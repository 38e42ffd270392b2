"""The layers of the core point one way: each package imports only the packages below it, the core
imports no server code, and ground truth stays with the simulator and scoring."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# bottom first: a package may import the ones before it in this list, never one after it
LAYERS = ["common", "scene", "sim", "mapping", "regions", "knowledge", "world", "planning", "oracle", "mission",
          "recording", "bench", "cli"]
SERVER_MODULES = ("server", "fastapi", "uvicorn", "viser", "starlette")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _core_files() -> list[Path]:
    return sorted(p for p in (ROOT / "explorer").rglob("*.py"))


def _layer(path: Path) -> str | None:
    parts = path.relative_to(ROOT / "explorer").parts
    return parts[0] if len(parts) > 1 and parts[0] in LAYERS else None


@pytest.mark.parametrize("path", _core_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_import_runs_up_a_layer_or_into_the_server(path: Path) -> None:
    mine = _layer(path)
    for name in _imports(path):
        assert name.split(".")[0] not in SERVER_MODULES, f"{path.name} imports {name}: the core imports no server"
        parts = name.split(".")
        if mine is None or parts[0] != "explorer" or len(parts) < 2 or parts[1] not in LAYERS:
            continue
        assert LAYERS.index(parts[1]) <= LAYERS.index(mine), f"{path.name} ({mine}) imports {name}, a layer above it"


def test_decision_code_never_reads_ground_truth() -> None:
    """Ground truth is for scoring: only the mission's scoring and its Mission (which scores) may
    import it; nothing under world, planning, knowledge or mapping does."""
    deciders = ("world", "planning", "knowledge", "mapping", "regions")
    for path in _core_files():
        if _layer(path) in deciders:
            assert not any("ground_truth" in n or "truth_cache" in n for n in _imports(path)), path
