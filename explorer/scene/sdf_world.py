"""Walls of a Gazebo world assembled from its tiles: the `<include>`s of a `.world`/`.sdf` file placed
by their poses, each model's collision geometry (meshes and boxes) taken from its `model.sdf`.

This is how the DARPA SubT worlds are built: a world file lists tiles (`model://tunnel_tile_5`) with a
pose each, and a tile's model.sdf holds its wall mesh and, for the tunnel tiles, thin boxes that are its
floor. Collision geometry is what a robot meets, so that is what becomes the scene's walls.

Poses follow SDF: `x y z roll pitch yaw`, rotation Rz(yaw) Ry(pitch) Rx(roll), a child's pose relative
to its parent (world include -> link -> collision). Mesh files are read with the scene importer's reader
(COLLADA units honoured; the up axis is left to the poses, as Gazebo does).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import trimesh

from explorer.errors import UserError


@dataclass(frozen=True)
class Placement:
    """One `<include>` of a world: `model` the name in `model://NAME`, `pose` (4, 4) world transform."""

    name: str
    model: str
    pose: np.ndarray


@dataclass(frozen=True)
class Collision:
    """One collision geometry of a model: `pose` (4, 4) relative to the model, and either `mesh_uri`
    (with `scale` (3,)) or `box_size_m` (3,)."""

    pose: np.ndarray
    mesh_uri: str | None = None
    scale: np.ndarray | None = None
    box_size_m: np.ndarray | None = None


def pose_matrix(text: str | None) -> np.ndarray:
    """(4, 4) transform of an SDF `<pose>` text "x y z roll pitch yaw" (empty: identity)."""
    values = [float(v) for v in (text or "").split()] or [0.0] * 6
    if len(values) != 6:
        raise ValueError(f"expected six numbers in a pose, got {text!r}")
    x, y, z, roll, pitch, yaw = values
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    out = np.eye(4)
    out[:3, :3] = rz @ ry @ rx
    out[:3, 3] = (x, y, z)
    return out


def _parse_xml(text: str, source: str, what: str) -> ET.Element:
    """The root element of `text`; a UserError naming `source` when it is not XML."""
    try:
        return ET.fromstring(text.lstrip())
    except ET.ParseError as exc:
        raise UserError(f"{source}: not a readable {what}: {exc}") from None


def _model_name(uri: str) -> str:
    return uri.strip().removeprefix("model://").split("/")[0]


def world_placements(world_xml: str, source: str = "<world>") -> list[Placement]:
    """Every `<include>` of a world file, in file order."""
    root = _parse_xml(world_xml, source, "SDF world")
    out = []
    for i, inc in enumerate(root.iter("include")):
        uri = inc.findtext("uri")
        if not uri:
            continue
        try:
            pose = pose_matrix(inc.findtext("pose"))
        except ValueError as exc:
            raise UserError(f"{source}: include {i} ({uri}): {exc}") from None
        out.append(Placement(name=inc.findtext("name") or f"include_{i}", model=_model_name(uri), pose=pose))
    return out


def model_collisions(model_xml: str, source: str = "<model.sdf>") -> list[Collision]:
    """The collision geometries (meshes and boxes) of a model.sdf, posed relative to the model."""
    root = _parse_xml(model_xml, source, "model.sdf")
    out = []
    for link in root.iter("link"):
        link_pose = pose_matrix(link.findtext("pose"))
        for col in link.iter("collision"):
            pose = link_pose @ pose_matrix(col.findtext("pose"))
            geom = col.find("geometry")
            if geom is None:
                continue
            mesh, box = geom.find("mesh"), geom.find("box")
            if mesh is not None and mesh.findtext("uri"):
                scale = np.array([float(v) for v in (mesh.findtext("scale") or "1 1 1").split()])
                out.append(Collision(pose=pose, mesh_uri=mesh.findtext("uri", "").strip(), scale=scale))
            elif box is not None and box.findtext("size"):
                size = np.array([float(v) for v in box.findtext("size", "").split()])
                out.append(Collision(pose=pose, box_size_m=size))
    return out


def _transform(vertices: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    return vertices @ matrix[:3, :3].T + matrix[:3, 3]


def assemble(placements: list[Placement], collisions_of: Callable[[str], list[Collision]],
             mesh_of: Callable[[str], tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """One triangle soup (vertices (n, 3) float64 metres, faces (m, 3) int64) of every placement's
    collision geometry. `collisions_of(model)` gives a model's collisions, `mesh_of(uri)` a mesh's
    (vertices, faces) in metres; both are called once per distinct argument."""
    collision_memo: dict[str, list[Collision]] = {}
    mesh_memo: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    parts_v: list[np.ndarray] = []
    parts_f: list[np.ndarray] = []
    offset = 0
    for place in placements:
        if place.model not in collision_memo:
            collision_memo[place.model] = collisions_of(place.model)
        for col in collision_memo[place.model]:
            if col.mesh_uri is not None:
                if col.mesh_uri not in mesh_memo:
                    mesh_memo[col.mesh_uri] = mesh_of(col.mesh_uri)
                v, f = mesh_memo[col.mesh_uri]
                v = v * (col.scale if col.scale is not None else 1.0)
            else:
                size = col.box_size_m if col.box_size_m is not None else np.zeros(3)
                box = trimesh.creation.box(extents=np.maximum(size, 1e-3))
                v, f = np.asarray(box.vertices), np.asarray(box.faces)
            parts_v.append(_transform(v, place.pose @ col.pose))
            parts_f.append(f + offset)
            offset += len(v)
    if not parts_v:
        raise UserError("the world places no model with collision geometry")
    return np.concatenate(parts_v), np.concatenate(parts_f).astype(np.int64)


def in_section(placements: list[Placement], lo: np.ndarray, hi: np.ndarray) -> list[Placement]:
    """The placements whose origin lies in the box lo..hi (metres, world frame)."""
    return [p for p in placements if np.all(p.pose[:3, 3] >= lo) and np.all(p.pose[:3, 3] <= hi)]
