"""The corpus: scenes beyond our own tunnels, named `corpus:NAME` wherever a scene name is taken.

Its catalogue is `scenes/corpus/corpus.yaml` (or `EXPLORER_CORPUS` for another catalogue file):
- `meshes`: scenes built from public meshes (a cave scan, DARPA SubT tiles assembled by a world's
  poses). Each names its source (repository, commit, paths), licence and how it is built. The meshes are
  not kept in the repository: `scripts/fetch_corpus.py` fetches them and builds the scene folders into
  the corpus's build folder (`built/` beside the catalogue, or `EXPLORER_CORPUS_DIR`).
- `generated`: random mines kept as a size and a seed (`gen-SIZE-SEED`), written on demand by
  `explorer.scene.generator` into the build folder (deterministic, so nothing is stored).

`splits.yaml` beside the catalogue says which scenes are for tuning and which for reporting.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from explorer.errors import SceneError, UnknownNameError, UserError

CORPUS_PREFIX = "corpus:"
DEFAULT_CATALOGUE = Path(__file__).resolve().parents[2] / "scenes" / "corpus" / "corpus.yaml"
SPLITS = ("tune", "report")


@dataclass(frozen=True)
class CorpusEntry:
    """One corpus scene. `kind`: "mesh" (built by the fetch script) or "generated" (size, seed).
    `spec`: the catalogue's mapping for it (source, licence, build recipe, scene keys)."""

    name: str
    kind: str
    description: str
    spec: dict = field(default_factory=dict)

    @property
    def size(self) -> str | None:
        return self.spec.get("size")

    @property
    def seed(self) -> int | None:
        return self.spec.get("seed")


def catalogue_path() -> Path:
    return Path(os.environ.get("EXPLORER_CORPUS") or DEFAULT_CATALOGUE)


def build_dir(catalogue: Path | None = None) -> Path:
    """Where corpus scene folders are built: EXPLORER_CORPUS_DIR, else `built/` beside the catalogue."""
    root = os.environ.get("EXPLORER_CORPUS_DIR")
    return Path(root) if root else (catalogue or catalogue_path()).parent / "built"


def load_catalogue(path: Path | None = None) -> dict[str, CorpusEntry]:
    """Every corpus entry by name, in catalogue order. Raises SceneError naming the file and field."""
    path = path or catalogue_path()
    file = str(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise SceneError(file, None, f"cannot read the corpus catalogue: {exc}") from None
    if not isinstance(data, dict):
        raise SceneError(file, None, "expected a mapping with 'meshes' and 'generated'")
    out: dict[str, CorpusEntry] = {}
    for name, spec in (data.get("meshes") or {}).items():
        if not isinstance(spec, dict) or "build" not in spec or "source" not in spec:
            raise SceneError(file, f"meshes.{name}", "expected a mapping with 'source' and 'build'")
        out[name] = CorpusEntry(name, "mesh", str(spec.get("description", "")), spec)
    for i, spec in enumerate(data.get("generated") or []):
        if not isinstance(spec, dict) or not isinstance(spec.get("seed"), int) or spec.get("size") not in (
                "small", "medium", "large"):
            raise SceneError(file, f"generated[{i}]", "expected {size: small|medium|large, seed: integer}")
        name = f"gen-{spec['size']}-{spec['seed']}"
        out[name] = CorpusEntry(name, "generated", f"generated {spec['size']} mine, seed {spec['seed']}", dict(spec))
    return out


def load_splits(catalogue: Path | None = None) -> dict[str, list[str]]:
    """{"tune": [names], "report": [names]} from splits.yaml beside the catalogue."""
    path = (catalogue or catalogue_path()).parent / "splits.yaml"
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise SceneError(str(path), None, f"cannot read the corpus splits: {exc}") from None
    entries = load_catalogue(catalogue)
    out: dict[str, list[str]] = {}
    for split in SPLITS:
        names = data.get(split) or []
        for name in names:
            if name not in entries:
                raise SceneError(str(path), split, f"{name!r} is not in the corpus catalogue")
        out[split] = list(names)
    both = set(out["tune"]) & set(out["report"])
    if both:
        raise SceneError(str(path), None, f"in both splits: {', '.join(sorted(both))}")
    return out


def split_names(split: str, catalogue: Path | None = None) -> list[str]:
    """The scene names of a split ("tune", "report" or "all": every catalogue entry)."""
    if split == "all":
        return list(load_catalogue(catalogue))
    if split not in SPLITS:
        raise UserError(f"--split: expected tune, report or all, got {split!r}")
    return load_splits(catalogue)[split]


def is_built(entry: CorpusEntry, catalogue: Path | None = None) -> bool:
    """Whether a mesh entry's scene folder has been built (generated entries always can be)."""
    return entry.kind == "generated" or (build_dir(catalogue) / entry.name / "scene.yaml").is_file()


def corpus_scene_path(name: str, catalogue: Path | None = None) -> Path:
    """The scene.yaml of corpus scene `name`, writing a generated mine first if it is not there yet.
    Raises UnknownNameError for a name not in the catalogue, UserError for a mesh not yet fetched."""
    entries = load_catalogue(catalogue)
    if name not in entries:
        raise UnknownNameError("corpus scene", name, list(entries))
    entry = entries[name]
    folder = build_dir(catalogue) / name
    if entry.kind == "generated":
        if not (folder / "scene.yaml").is_file():
            from explorer.scene.generator import generate_scene, write_scene

            try:
                write_scene(generate_scene(int(entry.spec["seed"]), entry.spec["size"], name=name), folder)
            except OSError as exc:
                raise UserError(f"cannot write the generated corpus scene {folder}: {exc}") from None
        return folder / "scene.yaml"
    if not (folder / "scene.yaml").is_file():
        raise UserError(f"corpus scene {name!r} is not fetched yet: run `python scripts/fetch_corpus.py {name}` "
                        f"(it builds {folder})")
    return folder / "scene.yaml"
