"""`import_mesh`: a real wall mesh becomes a scene folder (`scene.yaml` and `walls.ply`).

The mesh is read into the scene frame (`explorer.scene.mesh_import`), a start is chosen where there is
most room unless one is given (`explorer.scene.free_space.roomy_start`), the free space around the
start is checked for openings to the bounds (a leak: the mesh has a hole, or the scan stops short of
closing a passage), and the folder is written and loaded back once, so what was written is known to
load. Nothing is written when the mesh cannot be used.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh
import yaml

from explorer.errors import UserError
from explorer.scene.free_space import Opening, distance_grid, openings, raycasting_scene, roomy_start
from explorer.scene.mesh_import import WallMesh, read_wall_mesh
from explorer.scene.model import RobotSpec

MESH_FILE = "walls.ply"
START_ROOM_M = 0.2  # beyond the robot's radius: the planner's safety margin (0.1 m) and half a 0.2 m voxel


@dataclass
class ImportResult:
    """What `import_mesh` wrote: the scene.yaml path, the start, its clearance (metres, None when the
    start was given), the openings to the bounds (largest first) and the warnings."""

    scene_yaml: Path
    start: np.ndarray
    start_clearance_m: float | None
    openings: list[Opening] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def leak_message(self) -> str | None:
        """One line naming where the free space around the start reaches the bounds, or None."""
        if not self.openings:
            return None
        first = self.openings[0]
        more = f" and {len(self.openings) - 1} more place(s)" if len(self.openings) > 1 else ""
        return (f"the mesh leaks: free space connected to the start reaches the bounds at {first.describe()}{more}; "
                "the drone may fly out to the bounds there (close the mesh or crop it if that is not a portal)")


def scene_name_from(path: Path) -> str:
    """A scene name (`[A-Za-z0-9_-]+`) from a file name."""
    name = re.sub(r"[^A-Za-z0-9_-]+", "-", path.stem).strip("-")
    return name or "imported"


def choose_start(wall: WallMesh, robot: RobotSpec, start: np.ndarray | None
                 ) -> tuple[np.ndarray, float | None, list[Opening]]:
    """The start (given or the roomiest enclosed point), its clearance and the openings around it."""
    rc = raycasting_scene(wall.vertices, wall.faces)
    lo, hi = wall.bounds
    grid = distance_grid(rc, lo, hi)
    clearance: float | None = None
    if start is None:
        found = roomy_start(rc, grid, robot.radius_m + START_ROOM_M)
        if found is None:
            raise UserError(f"no point inside the mesh has {robot.radius_m + START_ROOM_M:.2f} m of room on every "
                            "side (or none is enclosed by it); give one with --start X,Y,Z")
        start, clearance = found
    return np.asarray(start, dtype=np.float64), clearance, openings(grid, np.asarray(start, dtype=np.float64))


def import_mesh(mesh_path: str | Path, out_dir: str | Path, start: np.ndarray | None = None, up: str | None = None,
                units: str | float | None = None, name: str | None = None, description: str | None = None,
                robot: RobotSpec | None = None, extra: dict | None = None) -> ImportResult:
    """Read `mesh_path`, choose or check the start, write `out_dir/scene.yaml` and `out_dir/walls.ply`.

    start: (3,) metres in the scene frame (after `up` and `units`), or None for the roomiest point.
    extra: more scene.yaml keys (e.g. `robot`, `missions`) written as given; the loader validates them.
    Raises UserError (nothing written) when the mesh cannot be read or the start is not usable."""
    from explorer.scene.format import Checker
    from explorer.scene.loader import check_start, load_scene, scene_from_mesh

    mesh_path, out = Path(mesh_path), Path(out_dir)
    wall = read_wall_mesh(mesh_path, up=up, units=units)
    robot = robot or RobotSpec()
    chosen, clearance, found = choose_start(wall, robot, start)
    scene_name = name or scene_name_from(mesh_path)
    text = description or (f"imported from {mesh_path.name} ({len(wall.faces):,} triangles, "
                           f"{wall.source_units_m:g} m per unit, {wall.source_up} up)")
    data: dict = {"name": scene_name, "description": text, "mesh": MESH_FILE,
                  "start": [round(float(v), 3) for v in chosen]}
    data.update(extra or {})
    check_start(Checker(str(out / "scene.yaml")), scene_from_mesh(scene_name, wall.vertices, wall.faces, chosen,
                                                                  robot=robot))
    try:
        out.mkdir(parents=True, exist_ok=True)
        trimesh.Trimesh(wall.vertices, wall.faces, process=False).export(str(out / MESH_FILE), file_type="ply")
        (out / "scene.yaml").write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    except OSError as exc:
        raise UserError(f"cannot write the scene folder {out}: {exc}") from None
    load_scene(out)  # what was written must load (the start is checked against the walls there)
    return ImportResult(scene_yaml=out / "scene.yaml", start=chosen, start_clearance_m=clearance, openings=found,
                        warnings=list(wall.warnings))
