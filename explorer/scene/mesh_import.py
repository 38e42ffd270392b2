"""Reading a real wall mesh into the scene frame (metres, z up) and checking that it can be a scene.

`read_wall_mesh(path, up, units)` loads PLY, OBJ, STL, GLB/GLTF or DAE (COLLADA, through pycollada)
with trimesh, flattens a multi-part file into one triangle soup, converts its units to metres and turns
its up axis to z. The defaults follow the file: a COLLADA file says its unit and up axis in its
`<asset>`, glTF is y-up metres by its specification, the others are taken as z-up metres.

`check_wall_mesh` refuses what the simulator cannot hold (too many triangles, a bounding box whose
ground truth would not fit in memory) with one line naming the limit, and warns of what it can hold
but a user should know (an open mesh, a size that looks like the wrong units).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from explorer.errors import UserError
from explorer.scene.limits import DEFAULT_LIMITS

MESH_SUFFIXES = (".ply", ".obj", ".stl", ".glb", ".gltf", ".dae")
UNITS_M = {"m": 1.0, "cm": 0.01, "mm": 0.001, "ft": 0.3048, "in": 0.0254}
MAX_TRIANGLES = DEFAULT_LIMITS.max_triangles  # the scene limits: a scene the loader would refuse is not written
WARN_TRIANGLES = 500_000  # decimate above this: nothing the sensor resolves is lost at 1 degree, 10 m
MAX_TRUTH_VOXELS = DEFAULT_LIMITS.max_truth_voxels
WARN_TRUTH_VOXELS = 30_000_000
TRUTH_RESOLUTION_M = 0.2
LARGEST_PLAUSIBLE_M = 5000.0  # an underground space larger than 5 km on a side is a unit mistake
SMALLEST_PLAUSIBLE_M = 1.5  # one smaller than 1.5 m on every side cannot hold a drone


@dataclass
class WallMesh:
    """A wall mesh in the scene frame: `vertices` (n, 3) float64 metres z up, `faces` (m, 3) int64.
    `source_units_m` and `source_up` say what the file was converted from; `warnings` are one-line
    notes for the user (open edges, a size that looks like the wrong unit)."""

    vertices: np.ndarray
    faces: np.ndarray
    source_units_m: float = 1.0
    source_up: str = "z"
    open_edges: int = 0
    warnings: list[str] = field(default_factory=list)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.vertices.min(axis=0), self.vertices.max(axis=0)


def _collada_asset(path: Path) -> tuple[float | None, str | None]:
    """(metres per unit, up axis "x"/"y"/"z") from a COLLADA file's <asset>, None where not said."""
    meter, up = None, None
    try:
        for _, elem in ET.iterparse(str(path), events=("end",)):
            tag = elem.tag.rsplit("}", 1)[-1]
            if tag == "unit" and meter is None:
                meter = float(elem.get("meter", "1"))
            elif tag == "up_axis" and up is None and elem.text:
                up = elem.text.strip()[0].lower()
            elif tag == "asset":
                break
    except (ET.ParseError, ValueError, OSError) as exc:
        raise UserError(f"{path}: not a readable COLLADA file: {exc}") from None
    return meter, up


def default_units_and_up(path: Path) -> tuple[float, str]:
    """What the file itself says, or the format's convention: (metres per unit, up axis)."""
    suffix = path.suffix.lower()
    if suffix == ".dae":
        meter, up = _collada_asset(path)
        return (meter or 1.0), (up or "y")  # COLLADA's default up axis is Y_UP
    if suffix in (".glb", ".gltf"):
        return 1.0, "y"
    return 1.0, "z"


def _to_z_up(vertices: np.ndarray, up: str) -> np.ndarray:
    """Rotate (n, 3) vertices so that the `up` axis ("x", "y" or "z") becomes +z (right-handed)."""
    x, y, z = vertices[:, 0], vertices[:, 1], vertices[:, 2]
    if up == "y":  # +90 degrees about x: y -> z, z -> -y
        return np.column_stack([x, -z, y])
    if up == "x":  # -90 degrees about y: x -> z, z -> -x
        return np.column_stack([-z, y, x])
    return vertices


def _load_triangles(path: Path) -> tuple[np.ndarray, np.ndarray]:
    try:
        loaded = trimesh.load(str(path), force=None, process=False)
    except ImportError as exc:
        raise UserError(f"{path}: reading {path.suffix} needs a library that is not installed ({exc})") from None
    except Exception as exc:  # trimesh raises many kinds for unreadable files
        raise UserError(f"{path}: could not load the mesh: {exc}") from None
    mesh = loaded.to_geometry() if isinstance(loaded, trimesh.Scene) and loaded.geometry else loaded
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise UserError(f"{path}: holds no triangles; expected a triangle mesh ({', '.join(MESH_SUFFIXES)})")
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def read_wall_mesh(path: str | Path, up: str | None = None, units: str | float | None = None) -> WallMesh:
    """Load `path` and bring it into the scene frame. `up`: "z", "y" or "x" (None: as the file or its
    format says); `units`: a name of UNITS_M or metres per unit (None: as the file says, else metres).
    Raises UserError naming the file on anything it cannot read."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: no such mesh file")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise UserError(f"{path}: unsupported mesh format {path.suffix or '(none)'!r}; expected one of "
                        f"{', '.join(MESH_SUFFIXES)}")
    file_units, file_up = default_units_and_up(path)
    if units is None:
        scale = file_units
    elif isinstance(units, str):
        if units not in UNITS_M:
            raise UserError(f"--units: expected one of {', '.join(UNITS_M)}, got {units!r}")
        scale = UNITS_M[units]
    else:
        scale = float(units)
    up_axis = (up or file_up).lower()
    if up_axis not in ("x", "y", "z"):
        raise UserError(f"--up: expected z, y or x, got {up!r}")
    vertices, faces = _load_triangles(path)
    vertices = _to_z_up(vertices * scale, up_axis)
    mesh = trimesh.Trimesh(vertices, faces, process=True)  # merges duplicate vertices: open edges are real
    wall = WallMesh(np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64),
                    source_units_m=scale, source_up=up_axis)
    check_wall_mesh(wall, str(path))
    return wall


def open_edge_count(faces: np.ndarray) -> int:
    """How many edges of the (m, 3) faces belong to one triangle only (0 for a closed mesh)."""
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return int(np.count_nonzero(counts == 1))


def truth_voxels(lo: np.ndarray, hi: np.ndarray, resolution_m: float = TRUTH_RESOLUTION_M) -> int:
    """Voxels of a ground-truth grid over the box lo..hi at `resolution_m`."""
    return int(np.prod(np.maximum(np.ceil((np.asarray(hi) - np.asarray(lo)) / resolution_m), 1)))


def check_wall_mesh(wall: WallMesh, name: str) -> None:
    """Raise UserError past the hard limits; append warnings to `wall.warnings` past the soft ones."""
    n = len(wall.faces)
    if n > MAX_TRIANGLES:
        raise UserError(f"{name}: {n:,} triangles, more than the {MAX_TRIANGLES:,} a scene may hold; decimate it "
                        "first (e.g. quadric decimation)")
    lo, hi = wall.bounds
    extent = hi - lo
    voxels = truth_voxels(lo, hi)
    if voxels > MAX_TRUTH_VOXELS:
        raise UserError(f"{name}: its bounding box {_fmt(extent)} m needs {voxels:,} ground-truth voxels at "
                        f"{TRUTH_RESOLUTION_M} m, more than the limit of {MAX_TRUTH_VOXELS:,}; crop it or check "
                        "its units (--units)")
    if float(extent.max()) > LARGEST_PLAUSIBLE_M or float(extent.max()) < SMALLEST_PLAUSIBLE_M:
        wall.warnings.append(f"{name}: {_fmt(extent)} m across after conversion at {wall.source_units_m:g} m per "
                             "unit: that looks like the wrong units; pass --units")
    if n > WARN_TRIANGLES:
        wall.warnings.append(f"{name}: {n:,} triangles (above {WARN_TRIANGLES:,}): scans and ground truth will be "
                             "slow; consider decimating")
    if voxels > WARN_TRUTH_VOXELS:
        wall.warnings.append(f"{name}: {voxels:,} ground-truth voxels (above {WARN_TRUTH_VOXELS:,}): the first "
                             "mission computes its ground truth for minutes and holds it in memory")
    wall.open_edges = open_edge_count(wall.faces)
    if wall.open_edges:
        wall.warnings.append(f"{name}: the mesh is not closed ({wall.open_edges:,} open edges); free space is "
                             "found by flood fill from the start, and holes the drone fits through are reported")


def _fmt(values: np.ndarray) -> str:
    return " x ".join(f"{v:.4g}" for v in np.asarray(values, dtype=float))


def grid_resolution(lo: np.ndarray, hi: np.ndarray, max_voxels: int, finest_m: float) -> float:
    """The finest voxel edge (>= `finest_m`) at which the box lo..hi holds at most `max_voxels`."""
    volume = float(np.prod(np.maximum(np.asarray(hi) - np.asarray(lo), 1e-6)))
    return max(finest_m, math.ceil((volume / max_voxels) ** (1.0 / 3.0) * 100.0) / 100.0)
