"""The oracle is for scoring only: nothing the drone decides with imports it (checked on the import
graph of the sources, so a lazy import inside a function counts too)."""

from __future__ import annotations

import ast
from pathlib import Path

import explorer

ROOT = Path(explorer.__file__).parent
DECIDING = ("mission", "planning", "mapping", "regions", "knowledge", "world", "common", "sim", "scene")
SCORING = {ROOT / "mission" / "scoring.py"}  # attaches the oracle's ratios to a finished mission's metrics


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return found


def test_no_decision_module_imports_the_oracle() -> None:
    offenders = []
    for package in DECIDING:
        for path in sorted((ROOT / package).rglob("*.py")) if (ROOT / package).is_dir() else []:
            if path in SCORING:
                continue
            if any(name == "explorer.oracle" or name.startswith("explorer.oracle.") for name in imported_modules(path)):
                offenders.append(str(path.relative_to(ROOT)))
    assert offenders == []


def test_only_scoring_brings_the_oracle_into_a_mission() -> None:
    assert any(name.startswith("explorer.oracle") for name in imported_modules(ROOT / "mission" / "scoring.py"))
    mission_modules = [p for p in (ROOT / "mission").glob("*.py") if p not in SCORING]
    assert mission_modules  # the check above looked at something
    assert not any(name.startswith("explorer.oracle") for p in mission_modules for name in imported_modules(p))


def test_the_import_check_sees_a_lazy_import(tmp_path) -> None:
    sneaky = tmp_path / "sneaky.py"
    sneaky.write_text("def decide():\n    from explorer.oracle import compute_oracle\n    return compute_oracle\n")
    assert "explorer.oracle" in imported_modules(sneaky)
