"""The scenes the console offers: the bundled ones (`explorer.scene.list_scenes`) and the ones users
uploaded into `data_dir/scenes/<name>/`. Loads through the core loader only, keeps the most recently
used loaded scenes in memory, caches their ground-truth volumes and preview PNGs in the data dir's
cache folder (size-capped with the core's caches: `explorer.common.disk_cache`), and validates
uploads before anything is stored: a refused upload leaves no file and no cache entry behind.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
import shutil
import threading
import uuid
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import yaml

from explorer.common import disk_cache
from explorer.errors import SceneError, UnknownNameError, UserError
from explorer.log import get_logger
from explorer.scene.model import Scene

log = get_logger(__name__)

SCENE_NAME_RE = re.compile(r"^[A-Za-z0-9_-]{1,64}$")
FILE_NAME_RE = re.compile(r"^[A-Za-z0-9_-][A-Za-z0-9_.-]{0,127}$")
MAX_UPLOAD_FILES = 16
MAX_LOADED_SCENES = 16  # loaded scenes kept in memory (a large one holds tens of MB of mesh)
GROUND_TRUTH_RESOLUTION_M = 0.2


class UploadError(UserError):
    """An upload that is refused: `status` is the HTTP status it maps to (413 too big, 409 exists,
    422 invalid)."""

    def __init__(self, message: str, status: int = 422) -> None:
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class GroundTruthVolumes:
    reachable_free_volume_m3: float
    feasible_free_volume_m3: float
    resolution_m: float


def check_scene_name(name: str) -> str:
    if not SCENE_NAME_RE.match(name):
        raise UserError(f"scene: {name!r} is not a scene name (letters, digits, '-' and '_', at most 64)")
    return name


class SceneCatalog:
    """Bundled plus uploaded scenes, by name."""

    def __init__(self, uploads_dir: Path, cache_dir: Path, max_upload_bytes: int,
                 max_cache_bytes: int = disk_cache.DEFAULT_MAX_BYTES, max_uploaded_scenes: int = 200) -> None:
        self.uploads_dir = Path(uploads_dir)
        self.max_uploaded_scenes = max_uploaded_scenes
        self.cache_dir = Path(cache_dir)
        self.max_upload_bytes = max_upload_bytes
        self.max_cache_bytes = max_cache_bytes
        self._lock = threading.Lock()
        self._scenes: OrderedDict[str, tuple[str, Scene]] = OrderedDict()
        self._gt_locks: dict[str, threading.Lock] = {}
        self._incoming: set[str] = set()  # names of uploads being validated right now

    # -- names --------------------------------------------------------------------------------------

    def bundled(self) -> list[str]:
        from explorer.scene import list_scenes

        return sorted(list_scenes())

    def uploaded(self) -> list[str]:
        if not self.uploads_dir.is_dir():
            return []
        return sorted(p.name for p in self.uploads_dir.iterdir()
                      if (p / "scene.yaml").is_file() and SCENE_NAME_RE.match(p.name))

    def names(self) -> list[tuple[str, str]]:
        """(name, origin) with origin "bundled" | "uploaded"; a bundled name wins."""
        bundled = self.bundled()
        return [(n, "bundled") for n in bundled] + [(n, "uploaded") for n in self.uploaded()
                                                     if n not in bundled]

    def origin(self, name: str) -> str:
        check_scene_name(name)
        for known, origin in self.names():
            if known == name:
                return origin
        raise UnknownNameError("scene", name, [n for n, _ in self.names()])

    # -- loading ------------------------------------------------------------------------------------

    def _source_key(self, name: str) -> tuple[str, object]:
        origin = self.origin(name)
        if origin == "uploaded":
            yaml_path = self.uploads_dir / name / "scene.yaml"
            return origin, yaml_path.stat().st_mtime_ns
        return origin, None

    def load(self, name: str) -> Scene:
        """The loaded scene (cached). Raises UnknownNameError / SceneError."""
        origin, stamp = self._source_key(name)
        key = f"{origin}:{stamp}"
        with self._lock:
            cached = self._scenes.get(name)
            if cached is not None and cached[0] == key:
                self._scenes.move_to_end(name)
                return cached[1]
        from explorer.scene import load_scene

        scene = load_scene(str(self.uploads_dir / name) if origin == "uploaded" else name)
        self._remember(name, key, scene)
        return scene

    def _remember(self, name: str, key: str, scene: Scene) -> None:
        with self._lock:
            self._scenes[name] = (key, scene)
            self._scenes.move_to_end(name)
            while len(self._scenes) > MAX_LOADED_SCENES:
                self._scenes.popitem(last=False)

    def _digest(self, scene: Scene) -> str:
        h = hashlib.sha1()
        h.update(scene.name.encode())
        h.update(scene.vertices.tobytes())
        h.update(scene.faces.tobytes())
        h.update(scene.start.tobytes())
        h.update(repr(scene.robot).encode())
        for hz in scene.hazards:
            h.update(repr((hz.name, hz.box.min.tolist(), hz.box.max.tolist(), hz.gas, hz.vision)).encode())
        return h.hexdigest()[:16]

    def ground_truth(self, name: str) -> GroundTruthVolumes:
        """Reachable / feasible free volume from `explorer.sim.ground_truth` (scoring only), cached on
        disk by scene content so it is computed once per scene."""
        scene = self.load(name)
        path = self.cache_dir / f"{name}-{self._digest(scene)}.gt.json"
        with self._lock:
            lock = self._gt_locks.setdefault(name, threading.Lock())
        with lock:
            if path.is_file():
                try:
                    volumes = GroundTruthVolumes(**json.loads(path.read_text()))
                    disk_cache.touch(path)
                    return volumes
                except (OSError, ValueError, TypeError):
                    log.warning("ignoring unreadable ground-truth file %s", path)
            from explorer.sim.ground_truth import compute_ground_truth

            gt = compute_ground_truth(scene, resolution_m=GROUND_TRUTH_RESOLUTION_M)
            volumes = GroundTruthVolumes(float(gt.reachable_free_volume_m3),
                                         float(gt.feasible_free_volume_m3), GROUND_TRUTH_RESOLUTION_M)
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f"{path.name}.{uuid.uuid4().hex[:6]}.tmp")
            tmp.write_text(json.dumps(volumes.__dict__))
            tmp.replace(path)
            disk_cache.evict(self.cache_dir, self.max_cache_bytes)
            return volumes

    def preview_png(self, name: str) -> Path:
        """A top-view PNG from the core's scene preview, cached on disk by scene content."""
        scene = self.load(name)
        path = self.cache_dir / f"{name}-{self._digest(scene)}.preview.png"
        if path.is_file():
            disk_cache.touch(path)
            return path
        from explorer.scene.preview import render_preview

        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{uuid.uuid4().hex[:6]}.tmp.png")
        render_preview(scene, tmp)
        tmp.replace(path)
        disk_cache.evict(self.cache_dir, self.max_cache_bytes)
        return path

    # -- upload -------------------------------------------------------------------------------------

    def upload(self, files: list[tuple[str, bytes]]) -> str:
        """Validate and store an uploaded scene: one yaml file (stored as scene.yaml) plus the mesh
        files it names. Returns the scene name. Raises UploadError naming what is wrong."""
        yaml_name, text, names = self._check_files(files)
        spec = self._check_yaml(yaml_name, text, names)
        name = spec["name"]
        if name in self.bundled():
            raise UploadError(f"name: a bundled scene is already called {name!r}; choose another name", 409)
        with self._lock:  # one upload of a name at a time: the others are told it exists (409)
            if name in self._incoming or (self.uploads_dir / name).exists():
                raise UploadError(f"name: an uploaded scene {name!r} exists already", 409)
            if len(self.uploaded()) + len(self._incoming) >= self.max_uploaded_scenes:
                raise UploadError(f"files: this server keeps {self.max_uploaded_scenes} uploaded scenes at most "
                                  "(max_uploaded_scenes); remove one from its data dir first", 507)
            self._incoming.add(name)
        try:
            return self._store(name, yaml_name, files)
        finally:
            with self._lock:
                self._incoming.discard(name)

    def _store(self, name: str, yaml_name: str, files: list[tuple[str, bytes]]) -> str:
        """Write the files into a fresh folder, load them there (no cache touched), and move the folder
        into place; whatever fails leaves nothing behind."""
        self.uploads_dir.mkdir(parents=True, exist_ok=True)
        incoming = self.uploads_dir / f".incoming-{uuid.uuid4().hex[:8]}"
        incoming.mkdir()
        try:
            for filename, data in files:
                target = "scene.yaml" if filename == yaml_name else filename
                (incoming / target).write_bytes(data)
            try:
                from explorer.scene import load_scene

                scene = load_scene(str(incoming / "scene.yaml"), cache=False)  # a refusal leaves no cache entry
            except SceneError as exc:
                where = f"{exc.field}: " if exc.field else ""
                raise UploadError(f"{yaml_name}: {where}{exc.detail}") from None
            except UserError as exc:
                raise UploadError(f"{yaml_name}: {exc}") from None
            except Exception as exc:  # the loader must not crash on user files, but refuse if it does
                log.exception("scene loader failed on an upload")
                why = f"{type(exc).__name__}: {exc}"
                raise UploadError(f"{yaml_name}: the scene could not be loaded ({why})") from None
            try:
                incoming.rename(self.uploads_dir / name)
            except OSError:  # another process stored the name meanwhile (the folder is not empty)
                raise UploadError(f"name: an uploaded scene {name!r} exists already", 409) from None
        finally:
            if incoming.exists():
                shutil.rmtree(incoming, ignore_errors=True)
        stored = self.uploads_dir / name / "scene.yaml"
        self._remember(name, f"uploaded:{stored.stat().st_mtime_ns}", dataclasses.replace(scene, source=stored))
        log.info("stored uploaded scene %s", name)
        return name

    def _check_files(self, files: list[tuple[str, bytes]]) -> tuple[str, str, set[str]]:
        if not files:
            raise UploadError("files: expected a scene yaml file and its mesh files")
        if len(files) > MAX_UPLOAD_FILES:
            raise UploadError(f"files: at most {MAX_UPLOAD_FILES} files, got {len(files)}")
        total = sum(len(data) for _, data in files)
        if total > self.max_upload_bytes:
            raise UploadError(f"files: the upload is {total} bytes, more than the limit of "
                              f"{self.max_upload_bytes} bytes", 413)
        names: set[str] = set()
        for filename, _ in files:
            if not FILE_NAME_RE.match(filename) or ".." in filename:
                raise UploadError(f"files: file name {filename!r} is not allowed (a plain name of letters, "
                                  "digits, '.', '-' and '_'; no folders)")
            if filename in names:
                raise UploadError(f"files: {filename!r} was given twice")
            names.add(filename)
        yamls = [n for n in names if n.lower().endswith((".yaml", ".yml"))]
        if len(yamls) != 1:
            raise UploadError(f"files: expected exactly one .yaml file, got {len(yamls)}")
        data = dict(files)[yamls[0]]
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise UploadError(f"{yamls[0]}: not UTF-8 text") from None
        return yamls[0], text, names

    def _check_yaml(self, yaml_name: str, text: str, names: set[str]) -> dict:
        try:
            spec = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" (line {mark.line + 1})" if mark is not None else ""
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise UploadError(f"{yaml_name}: not valid YAML{where}: {problem}") from None
        if not isinstance(spec, dict):
            raise UploadError(f"{yaml_name}: expected a mapping of scene fields at the top level")
        name = spec.get("name")
        if not isinstance(name, str) or not SCENE_NAME_RE.match(name):
            raise UploadError(f"{yaml_name}: name: expected letters, digits, '-' and '_' (at most 64), "
                              f"got {name!r}")
        mesh = spec.get("mesh")
        if mesh is not None:
            if not isinstance(mesh, str) or not FILE_NAME_RE.match(mesh) or ".." in mesh:
                raise UploadError(f"{yaml_name}: mesh: expected the plain name of an uploaded file, "
                                  f"got {mesh!r}")
            if mesh not in names:
                raise UploadError(f"{yaml_name}: mesh: {mesh!r} was not uploaded with the scene")
        return spec
