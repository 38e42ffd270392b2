"""Finding, reading and meshing scenes: `load_scene(name_or_path) -> Scene`, `list_scenes()`.

A scene is a bundled name (a folder under the repository's `scenes/`, or under a folder listed in
the `EXPLORER_SCENES_DIR` environment variable, `os.pathsep`-separated), `corpus:NAME` for a scene of
the corpus (`explorer.scene.corpus`), a folder holding `scene.yaml`, or a path to a yaml file.
Procedural networks are meshed once per spec and cached, in memory (the most recent, up to
MESH_MEMO_BYTES) and as a .ply under `meshes/` in the caches' shared folder
(`explorer.common.disk_cache`, size-capped), when writable. `cache=False` loads a scene without
reading or leaving anything in either (a server validating an upload it may refuse).
"""

from __future__ import annotations

import hashlib
import json
import os
import threading
from collections import OrderedDict
from pathlib import Path

import numpy as np
import open3d as o3d
import trimesh
import yaml

from explorer.common import disk_cache
from explorer.errors import SceneError, UnknownNameError
from explorer.log import get_logger
from explorer.scene import network as network_mesher
from explorer.scene.corpus import CORPUS_PREFIX, corpus_scene_path
from explorer.scene.format import (
    DEFAULT_MISSIONS,
    NAME_PATTERN,
    TOP_KEYS,
    Checker,
    check_box_cost,
    check_network_cost,
    check_triangles,
    parse_hazards,
    parse_missions,
    parse_network,
    parse_robot,
    parse_sensor,
)
from explorer.scene.limits import DEFAULT_LIMITS, SceneLimits
from explorer.scene.model import Hazard, MissionPreset, NetworkSpec, RobotSpec, Scene, SensorSpec

log = get_logger(__name__)

BUNDLED_SCENES_DIR = Path(__file__).resolve().parents[2] / "scenes"
MESH_MEMO_BYTES = 256 * 1024**2  # meshes kept in memory, most recently used first
_MESH_MEMO: OrderedDict[str, tuple[np.ndarray, np.ndarray]] = OrderedDict()
_MEMO_LOCK = threading.Lock()


def scene_dirs() -> list[Path]:
    """Folders searched for scene names: EXPLORER_SCENES_DIR entries first, then the bundled ones."""
    extra = [Path(p) for p in os.environ.get("EXPLORER_SCENES_DIR", "").split(os.pathsep) if p]
    return [*extra, BUNDLED_SCENES_DIR]


def list_scenes() -> list[str]:
    """Names of every scene folder (holding a scene.yaml) in `scene_dirs()`, sorted."""
    names: set[str] = set()
    for folder in scene_dirs():
        if folder.is_dir():
            names.update(p.parent.name for p in folder.glob("*/scene.yaml"))
    return sorted(names)


def resolve_scene_path(name_or_path: str | Path) -> Path:
    """The scene.yaml a name or path refers to. Raises UnknownNameError / SceneError."""
    text = str(name_or_path)
    if text.startswith(CORPUS_PREFIX):
        return corpus_scene_path(text[len(CORPUS_PREFIX):])
    path = Path(name_or_path).expanduser()
    if path.is_dir():
        if not (path / "scene.yaml").is_file():
            raise SceneError(str(path), None, "folder has no scene.yaml")
        return path / "scene.yaml"
    if path.is_file():
        return path
    if NAME_PATTERN.match(text):
        for folder in scene_dirs():
            candidate = folder / text / "scene.yaml"
            if candidate.is_file():
                return candidate
        raise UnknownNameError("scene", text, list_scenes())
    raise SceneError(text, None, "no such file or folder")


def load_scene(name_or_path: str | Path, limits: SceneLimits = DEFAULT_LIMITS, cache: bool = True) -> Scene:
    """Load, validate and mesh a scene. Raises SceneError naming the file and the field on bad input,
    and on a scene that would cost more than `limits` allow (checked before anything is meshed).
    `cache`: use the mesh caches (False: neither read nor write them)."""
    path = resolve_scene_path(name_or_path)
    file = str(path)
    data = _read_yaml(path, limits)
    return scene_from_dict(data, file=file, base_dir=path.parent, source=path, limits=limits, cache=cache)


def _read_yaml(path: Path, limits: SceneLimits) -> object:
    file = str(path)
    try:
        size = path.stat().st_size
        if size > limits.max_yaml_bytes:
            raise SceneError(file, None, f"the file is {size} bytes, more than the limit of {limits.max_yaml_bytes} "
                             "(max_yaml_bytes)")
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise SceneError(file, None, f"not valid YAML{where}: {getattr(exc, 'problem', exc)}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(file, None, f"cannot read: {exc}") from None
    except (ValueError, RecursionError) as exc:  # an integer of thousands of digits, nesting too deep
        raise SceneError(file, None, f"not valid YAML: {str(exc).splitlines()[0][:120]}") from None


def scene_from_dict(data: object, file: str = "<scene>", base_dir: Path | None = None,
                    source: Path | None = None, limits: SceneLimits = DEFAULT_LIMITS, cache: bool = True) -> Scene:
    """Validate the parsed yaml `data` and build the Scene (meshing a network if there is one). What
    the scene would cost is checked against `limits` before the mesh is built or loaded."""
    c = Checker(file, limits)
    c.mapping(data, "", TOP_KEYS, {"name", "start"})
    assert isinstance(data, dict)
    name = c.name(data["name"], "name")
    description = "" if data.get("description") is None else c.string(data["description"], "description")
    if ("mesh" in data) == ("network" in data):
        raise c.fail("mesh", "expected exactly one of 'mesh' (a file) or 'network' (a procedural network)")
    start = c.vec3(data["start"], "start")
    bounds = None
    if data.get("bounds") is not None:
        box = c.box(data["bounds"], "bounds")
        bounds = (box.min, box.max)
        check_box_cost(c, box.min, box.max, "bounds")
    hazards = parse_hazards(c, data.get("hazards"))
    robot = parse_robot(c, data.get("robot"))
    sensor = parse_sensor(c, data.get("sensor"))
    missions = parse_missions(c, data.get("missions"))
    spec = None
    if "network" in data:
        spec = parse_network(c, data["network"])
        check_network_cost(c, spec, bounds)
        vertices, faces = mesh_network_cached(spec, bounds) if cache else network_mesher.mesh_network(spec, bounds)
        check_triangles(c, len(faces), "network")
    else:
        vertices, faces = _load_mesh_file(c, data["mesh"], base_dir or Path.cwd())
        check_triangles(c, len(faces), "mesh")
    lo, hi = bounds if bounds is not None else (vertices.min(axis=0), vertices.max(axis=0))
    if bounds is None:
        check_box_cost(c, lo, hi, "mesh")
    scene = Scene(name=name, description=description, vertices=vertices, faces=faces, start=start,
                  bounds_min=np.asarray(lo, dtype=np.float64), bounds_max=np.asarray(hi, dtype=np.float64),
                  hazards=hazards, robot=robot, sensor=sensor, missions=missions, network=spec, source=source)
    check_start(c, scene)
    return scene


def _load_mesh_file(c: Checker, value: object, base_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    rel = c.string(value, "mesh")
    path = (base_dir / rel).resolve()
    if not path.is_file():
        raise c.fail("mesh", f"mesh file not found: {path}")
    size = path.stat().st_size
    if size > c.limits.max_mesh_file_bytes:
        raise c.fail("mesh", f"{path.name} is {size} bytes, more than the limit of {c.limits.max_mesh_file_bytes} "
                     "(max_mesh_file_bytes)")
    try:
        mesh = trimesh.load(str(path), force="mesh", process=True)
    except Exception as exc:  # trimesh raises many kinds for unreadable files
        raise c.fail("mesh", f"could not load mesh {path.name}: {exc}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise c.fail("mesh", f"{path.name} holds no triangles; expected a triangle mesh (PLY, OBJ, STL, GLB)")
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def check_start(c: Checker, scene: Scene) -> None:
    """The start must lie in the bounds, in the tunnels (not in rock) and clear of the walls."""
    s = scene.start
    if np.any(s < scene.bounds_min) or np.any(s > scene.bounds_max):
        raise c.fail("start", f"{s.tolist()} lies outside the bounds {scene.bounds_min.tolist()} .. "
                     f"{scene.bounds_max.tolist()}")
    rc = o3d.t.geometry.RaycastingScene()
    rc.add_triangles(o3d.core.Tensor.from_numpy(np.ascontiguousarray(scene.vertices, dtype=np.float32)),
                     o3d.core.Tensor.from_numpy(np.ascontiguousarray(scene.faces, dtype=np.uint32)))
    query = o3d.core.Tensor.from_numpy(np.ascontiguousarray(s[None], dtype=np.float32))
    if scene.network is not None:
        bounds = (scene.bounds_min, scene.bounds_max)
        if not network_mesher.point_in_network(scene.network, s, bounds)[0]:
            raise c.fail("start", f"{s.tolist()} lies in rock: not inside any tunnel or chamber")
    elif trimesh.Trimesh(scene.vertices, scene.faces, process=False).is_watertight and \
            rc.compute_occupancy(query).numpy()[0] < 0.5:
        raise c.fail("start", f"{s.tolist()} lies outside the closed wall mesh (in rock)")
    dist = float(rc.compute_distance(query).numpy()[0])
    if dist < scene.robot.radius_m:
        raise c.fail("start", f"{s.tolist()} is {dist:.2f} m from a wall; the robot (radius "
                     f"{scene.robot.radius_m:g} m) needs at least its radius")


def _cache_dir() -> Path:
    return disk_cache.cache_root() / "meshes"


def _spec_key(spec: NetworkSpec, bounds: tuple[np.ndarray, np.ndarray] | None) -> str:
    payload = {
        "version": network_mesher.MESHER_VERSION, "seed": spec.seed, "roughness": spec.roughness_m,
        "nodes": {k: list(v) for k, v in sorted(spec.nodes.items())},
        "tunnels": [[t.start, t.end, t.width_m, t.height_m] for t in spec.tunnels],
        "chambers": [[ch.at, list(ch.size_m)] for ch in spec.chambers],
        "bounds": None if bounds is None else [list(map(float, bounds[0])), list(map(float, bounds[1]))],
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:24]


def mesh_network_cached(spec: NetworkSpec, bounds: tuple[np.ndarray, np.ndarray] | None
                        ) -> tuple[np.ndarray, np.ndarray]:
    """`network.mesh_network` behind an in-memory and an on-disk (.ply) cache keyed by the spec's hash."""
    key = _spec_key(spec, bounds)
    with _MEMO_LOCK:
        if key in _MESH_MEMO:
            _MESH_MEMO.move_to_end(key)
            return _MESH_MEMO[key]
    path = _cache_dir() / f"network-{key}.ply"
    result = None
    if path.is_file():
        try:
            mesh = trimesh.load_mesh(str(path), process=False)
            result = (np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64))
            disk_cache.touch(path)
        except Exception as exc:  # a damaged cache file: rebuild it
            log.warning("ignoring unreadable mesh cache %s: %s", path, exc)
    if result is None:
        result = network_mesher.mesh_network(spec, bounds)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            trimesh.Trimesh(*result, process=False).export(str(tmp), file_type="ply")
            tmp.replace(path)
            disk_cache.evict()
        except OSError as exc:
            log.debug("mesh cache not written (%s)", exc)
    _remember(key, result)
    return result


def _remember(key: str, mesh: tuple[np.ndarray, np.ndarray]) -> None:
    """Keep `mesh` in memory, dropping the least recently used ones beyond MESH_MEMO_BYTES."""
    with _MEMO_LOCK:
        _MESH_MEMO[key] = mesh
        _MESH_MEMO.move_to_end(key)
        total = sum(v.nbytes + f.nbytes for v, f in _MESH_MEMO.values())
        while total > MESH_MEMO_BYTES and len(_MESH_MEMO) > 1:
            _, (v, f) = _MESH_MEMO.popitem(last=False)
            total -= v.nbytes + f.nbytes


def scene_from_mesh(
    name: str,
    vertices: np.ndarray,
    faces: np.ndarray,
    start: np.ndarray,
    bounds_min: np.ndarray | None = None,
    bounds_max: np.ndarray | None = None,
    hazards: tuple[Hazard, ...] = (),
    robot: RobotSpec | None = None,
    sensor: SensorSpec | None = None,
    missions: dict[str, MissionPreset] | None = None,
    description: str = "",
) -> Scene:
    """A Scene straight from arrays (for tests): `vertices` (n, 3) metres, `faces` (m, 3) indices.
    Bounds default to the mesh bounds, missions to {"unlimited": no budget}. Not validated."""
    v = np.asarray(vertices, dtype=np.float64)
    return Scene(
        name=name, description=description, vertices=v, faces=np.asarray(faces, dtype=np.int64),
        start=np.asarray(start, dtype=np.float64),
        bounds_min=np.asarray(v.min(axis=0) if bounds_min is None else bounds_min, dtype=np.float64),
        bounds_max=np.asarray(v.max(axis=0) if bounds_max is None else bounds_max, dtype=np.float64),
        hazards=tuple(hazards), robot=robot or RobotSpec(), sensor=sensor or SensorSpec(),
        missions=dict(missions) if missions is not None else dict(DEFAULT_MISSIONS),
    )
