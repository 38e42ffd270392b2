"""What a remote worker needs to rebuild a sweep's scene, without the driver's files.

A `SceneRef` is small and travels with every mission task:
- `bundled`: a scene of the repository's `scenes/` by name (every node has the same checkout); the
  hash of its scene.yaml is checked on the worker, so a node with other scene files fails clearly.
- `generated`: a random mine by size and seed (`explorer.scene.generator` is deterministic).
- `mesh`: a scene folder whose mesh is a file (the corpus's built scenes, a folder path). Its bytes
  (scene.yaml and the mesh file it names) go once into the object store (`payload`); the worker
  writes them into a folder named by their content hash under the caches' folder and loads that.

`content_hash` names the scene's content in the results store's key: a re-fetched mesh that
changed is a new scene.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import yaml

from explorer.errors import UserError
from explorer.scene.model import Scene

_MEMO: OrderedDict[str, Scene] = OrderedDict()  # a worker's scenes, most recently used last
_MEMO_SIZE = 4
_GEN = re.compile(r"^gen:(small|medium|large):(\d+)$")


@dataclass(frozen=True)
class SceneRef:
    """How to rebuild scene `name` (as the user named it). `kind`: bundled, generated or mesh;
    `size`/`seed`/`scene_name`: a generated mine's; `files`: a mesh scene's file names in its payload."""

    name: str
    kind: str
    content_hash: str
    size: str | None = None
    seed: int | None = None
    scene_name: str | None = None
    files: tuple[str, ...] = ()


def _hash(*parts: bytes) -> str:
    h = hashlib.blake2b(digest_size=16)
    for part in parts:
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return h.hexdigest()


def _generated_yaml(size: str, seed: int, scene_name: str) -> bytes:
    from explorer.scene.generator import generate_scene

    return yaml.safe_dump(generate_scene(seed, size, name=scene_name), sort_keys=True).encode()


def resolve(name: str) -> tuple[SceneRef, dict[str, bytes] | None]:
    """The SceneRef of scene `name` and, for a mesh scene, its payload {file name: bytes}. Raises
    UserError for a scene that cannot be found (a corpus mesh not fetched, say)."""
    from explorer.scene import list_scenes, resolve_scene_path
    from explorer.scene.corpus import CORPUS_PREFIX, load_catalogue

    gen = _GEN.match(name)
    if gen:
        size, seed = gen.group(1), int(gen.group(2))
        scene_name = f"generated-{size}-{seed}"
        return SceneRef(name, "generated", _hash(_generated_yaml(size, seed, scene_name)), size, seed, scene_name), None
    if name.startswith(CORPUS_PREFIX):
        entry = load_catalogue().get(name[len(CORPUS_PREFIX):])
        if entry is not None and entry.kind == "generated":
            size, seed = str(entry.size), int(entry.seed or 0)
            return SceneRef(name, "generated", _hash(_generated_yaml(size, seed, entry.name)), size, seed,
                            entry.name), None
    path = resolve_scene_path(name)
    text = path.read_bytes()
    data = yaml.safe_load(text)
    if not isinstance(data, dict):
        raise UserError(f"{path}: expected a scene mapping")
    if "mesh" not in data and name in list_scenes():
        return SceneRef(name, "bundled", _hash(text)), None
    payload = {"scene.yaml": text}
    if "mesh" in data:
        mesh = str(data["mesh"])
        mesh_path = (path.parent / mesh).resolve()
        if not mesh_path.is_relative_to(path.parent.resolve()) or not mesh_path.is_file():
            raise UserError(f"{path}: mesh {mesh!r} is not a file in the scene's folder")
        payload[mesh] = mesh_path.read_bytes()
    files = tuple(sorted(payload))
    return SceneRef(name, "mesh", _hash(*(f.encode() + payload[f] for f in files)), files=files), payload


def rebuild(ref: SceneRef, payload: dict[str, bytes] | None = None) -> Scene:
    """The Scene of `ref` on this worker (kept for the next mission of the same scene)."""
    if ref.content_hash in _MEMO:
        _MEMO.move_to_end(ref.content_hash)
        return _MEMO[ref.content_hash]
    scene = _build(ref, payload)
    _MEMO[ref.content_hash] = scene
    while len(_MEMO) > _MEMO_SIZE:
        _MEMO.popitem(last=False)
    return scene


def _build(ref: SceneRef, payload: dict[str, bytes] | None) -> Scene:
    from explorer.scene import load_scene, resolve_scene_path
    from explorer.scene.loader import scene_from_dict

    if ref.kind == "generated":
        text = _generated_yaml(str(ref.size), int(ref.seed or 0), str(ref.scene_name))
        return scene_from_dict(yaml.safe_load(text), file=f"<generated {ref.size} mine, seed {ref.seed}>")
    if ref.kind == "bundled":
        if _hash(resolve_scene_path(ref.name).read_bytes()) != ref.content_hash:
            raise UserError(f"scene {ref.name!r} on this node differs from the driver's: install the same "
                            "checkout on every node")
        return load_scene(ref.name)
    if payload is None:
        raise UserError(f"scene {ref.name!r}: a mesh scene needs its files")
    return load_scene(materialise(ref, payload))


def materialise(ref: SceneRef, payload: dict[str, bytes]) -> Path:
    """A folder holding the mesh scene's files, under the caches' folder, named by the content hash
    (written once per node, atomically: a folder renamed into place)."""
    from explorer.common.disk_cache import cache_root

    folder = cache_root() / "bench-scenes" / ref.content_hash
    if (folder / "scene.yaml").is_file():
        return folder
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=folder.parent, prefix=".tmp-"))
    for name in ref.files:
        target = (tmp / name).resolve()
        if not target.is_relative_to(tmp.resolve()):
            raise UserError(f"scene {ref.name!r}: file name {name!r} leaves the scene folder")
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(payload[name])
    try:
        os.rename(tmp, folder)
    except OSError:  # another worker of this node wrote it first
        import shutil

        shutil.rmtree(tmp, ignore_errors=True)
    return folder
