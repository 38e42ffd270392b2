"""Fetching the corpus's public meshes and building its scene folders (`scripts/fetch_corpus.py`).

A mesh entry of the catalogue names a repository, a commit and the files it needs. Files come from a
`Source`: raw files over HTTPS at that commit (the default), or a local git clone of the repository
(`--git owner/name=DIR`, read with `git show COMMIT:PATH`). Fetched files are kept under the build
folder's `.sources/`, and each is checked against the size the catalogue pins when it gives one.

Build kinds:
- `mesh`: one mesh file, imported as `explorer scene import` does.
- `sdf-world`: a Gazebo world assembled from its tiles (`explorer.scene.sdf_world`); `section`
  (`{min, max}`, metres) keeps the tiles whose origin lies in the box, `models_pattern` (a regular
  expression) the models whose name it matches (walls, not artifacts), `models` is the folder holding
  the tiles' `model.sdf` and meshes.
The scene folder gets `scene.yaml` (description with source and licence), `walls.ply` and
`LICENSE.txt` (the attribution and the licence the catalogue gives, and the repository's own licence
file when it names one).
"""

from __future__ import annotations

import re
import subprocess
import tempfile
import urllib.parse
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from explorer.errors import UserError
from explorer.log import get_logger
from explorer.scene.corpus import CorpusEntry, build_dir, load_catalogue
from explorer.scene.importer import ImportResult, import_mesh
from explorer.scene.mesh_import import read_wall_mesh
from explorer.scene.sdf_world import assemble, in_section, model_collisions, world_placements

log = get_logger(__name__)
RAW_URL = "https://raw.githubusercontent.com/{repo}/{commit}/{path}"
DOWNLOAD_TIMEOUT_S = 60.0


@dataclass
class Source:
    """Files of one repository at one commit: from a local clone (`git_dir`) or downloaded."""

    repo: str
    commit: str
    cache: Path
    git_dir: Path | None = None

    def path(self, rel: str) -> Path:
        """The local copy of `rel` (fetched once)."""
        local = self.cache / self.repo.replace("/", "+") / self.commit[:12] / rel
        if local.is_file():
            return local
        local.parent.mkdir(parents=True, exist_ok=True)
        data = self._read(rel)
        tmp = local.with_suffix(local.suffix + ".part")
        tmp.write_bytes(data)
        tmp.replace(local)
        return local

    def text(self, rel: str) -> str:
        return self.path(rel).read_text(encoding="utf-8")

    def _read(self, rel: str) -> bytes:
        if self.git_dir is not None:
            done = subprocess.run(["git", "--git-dir", str(self.git_dir), "show", f"{self.commit}:{rel}"],
                                  capture_output=True, check=False)
            if done.returncode != 0:
                raise UserError(f"{self.repo}@{self.commit[:12]}: no file {rel} in {self.git_dir}: "
                                f"{done.stderr.decode(errors='replace').strip()}")
            return done.stdout
        url = RAW_URL.format(repo=self.repo, commit=self.commit, path=urllib.parse.quote(rel))
        try:
            with urllib.request.urlopen(url, timeout=DOWNLOAD_TIMEOUT_S) as response:  # noqa: S310 (https only)
                return response.read()
        except OSError as exc:
            raise UserError(f"cannot download {url}: {exc}") from None


def _mesh_arrays(path: Path) -> tuple[np.ndarray, np.ndarray]:
    wall = read_wall_mesh(path, up="z")  # a tile's up axis is its pose's business, as in Gazebo
    return wall.vertices, wall.faces


def _world_mesh(source: Source, build: dict) -> tuple[np.ndarray, np.ndarray]:
    models = build["models"].rstrip("/")
    placements = world_placements(source.text(build["world"]), build["world"])
    if "section" in build:
        lo, hi = np.asarray(build["section"]["min"], float), np.asarray(build["section"]["max"], float)
        placements = in_section(placements, lo, hi)
    pattern = re.compile(build.get("models_pattern", ".*"))
    placements = [p for p in placements if pattern.match(p.model)]

    def collisions_of(model: str):
        return model_collisions(source.text(f"{models}/{model}/model.sdf"), f"{models}/{model}/model.sdf")

    def mesh_of(uri: str):
        return _mesh_arrays(source.path(f"{models}/{uri.removeprefix('model://')}"))

    return assemble(placements, collisions_of, mesh_of)


def licence_text(entry: CorpusEntry, source: Source) -> str:
    """LICENSE.txt of a built scene: what it is made of, whose it is, under which licence."""
    src = entry.spec["source"]
    lines = [f"{entry.name}: {entry.description}", "",
             f"Made from files of https://github.com/{src['repo']} at commit {src['commit']}:"]
    lines += [f"  {p}" for p in src.get("files", [])]
    lines += ["", f"Authors: {src.get('authors', 'see the repository')}", f"Licence: {src['licence']}"]
    if src.get("licence_note"):
        lines += ["", str(src["licence_note"]).strip()]
    if src.get("licence_file"):
        lines += ["", f"--- {src['licence_file']} of the repository ---", source.text(src["licence_file"]).strip()]
    lines += ["", "Changes: converted to one triangle mesh in metres, z up (walls.ply); "
              + str(entry.spec.get("changes", "no other change")).strip()]
    return "\n".join(lines) + "\n"


def build_entry(entry: CorpusEntry, out_root: Path, git_dirs: dict[str, Path] | None = None) -> ImportResult:
    """Fetch what `entry` needs and write its scene folder under `out_root`."""
    src = entry.spec["source"]
    source = Source(repo=src["repo"], commit=src["commit"], cache=out_root / ".sources",
                    git_dir=(git_dirs or {}).get(src["repo"]))
    build = entry.spec["build"]
    with tempfile.TemporaryDirectory() as tmp:
        if build["kind"] == "mesh":
            mesh_file = source.path(build["file"])
        elif build["kind"] == "sdf-world":
            vertices, faces = _world_mesh(source, build)
            mesh_file = Path(tmp) / "assembled.ply"
            trimesh.Trimesh(vertices, faces, process=False).export(str(mesh_file), file_type="ply")
        else:
            raise UserError(f"corpus entry {entry.name}: unknown build kind {build['kind']!r}")
        start = np.asarray(entry.spec["start"], float) if entry.spec.get("start") else None
        extra = {k: entry.spec[k] for k in ("robot", "sensor", "missions", "hazards") if k in entry.spec}
        description = f"{entry.description} Source: github.com/{src['repo']} ({src['commit'][:10]}); " \
                      f"licence: {src['licence']}."
        result = import_mesh(mesh_file, out_root / entry.name, start=start, up="z" if build["kind"] != "mesh"
                             else build.get("up"), units=build.get("units"), name=entry.name,
                             description=description, extra=extra)
    (out_root / entry.name / "LICENSE.txt").write_text(licence_text(entry, source), encoding="utf-8")
    return result


def build_corpus(names: list[str] | None = None, git_dirs: dict[str, Path] | None = None,
                 catalogue: Path | None = None) -> dict[str, ImportResult]:
    """Build the mesh entries `names` (default: all of them); returns what each import reported."""
    entries = load_catalogue(catalogue)
    chosen = names or [n for n, e in entries.items() if e.kind == "mesh"]
    out_root = build_dir(catalogue)
    results = {}
    for name in chosen:
        if name not in entries or entries[name].kind != "mesh":
            raise UserError(f"{name!r} is not a mesh scene of the corpus; expected one of "
                            f"{', '.join(n for n, e in entries.items() if e.kind == 'mesh')}")
        log.info("building corpus scene %s", name)
        results[name] = build_entry(entries[name], out_root, git_dirs)
    return results
