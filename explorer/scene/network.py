"""Meshing a procedural tunnel network (`network:` in scene.yaml) into the wall surface the sensor sees.

Each tunnel is a box of `width x height` along its segment (node to node, slopes honoured); it reaches
half its width beyond each end node, so that junctions and bends close and a dead-end node lies inside
the tunnel. A tunnel whose end node lies on or outside the scene bounds is a portal: it is extended
past the bounds and the mesh is cut open there (exploration stops at the bounds). Chambers are
axis-aligned boxes centred on their node in x and y, their floor level with the floor of the tallest
tunnel at that node. The solids are united with manifold3d (watertight result), refined to edges of
about `EDGE_M`, and every vertex is pushed along its normal by smooth seeded noise of amplitude
`roughness_m`. The surface's normals point into the rock; ray casting does not care.
"""

from __future__ import annotations

import numpy as np
import trimesh
from manifold3d import Manifold, OpType

from explorer.log import get_logger
from explorer.scene.model import NetworkSpec

log = get_logger(__name__)

EDGE_M = 0.45
PORTAL_OVERSHOOT_M = 1.0
MESHER_VERSION = 3  # bump when the geometry a spec produces changes (invalidates the mesh cache)


def node_array(spec: NetworkSpec, name: str) -> np.ndarray:
    return np.asarray(spec.nodes[name], dtype=np.float64)


def _frame(direction: np.ndarray) -> np.ndarray:
    """3x3 rotation whose columns are (along, across horizontal, up-ish) for a tunnel axis."""
    d = direction / np.linalg.norm(direction)
    across = np.cross([0.0, 0.0, 1.0], d)
    if np.linalg.norm(across) < 1e-9:  # vertical shaft
        across = np.array([0.0, 1.0, 0.0])
    across /= np.linalg.norm(across)
    up = np.cross(d, across)
    return np.column_stack([d, across, up])


def _on_or_outside(p: np.ndarray, bounds: tuple[np.ndarray, np.ndarray] | None) -> bool:
    if bounds is None:
        return False
    lo, hi = bounds
    return bool(np.any(p <= lo + 1e-6) or np.any(p >= hi - 1e-6))


def tunnel_box(
    a: np.ndarray, b: np.ndarray, width: float, height: float, extend_a: float, extend_b: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centre (3,), rotation (3,3), extents (3,)) of the oriented box of a tunnel from `a` to `b`."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    rot = _frame(axis)
    d = rot[:, 0]
    p0 = a - d * extend_a
    p1 = b + d * extend_b
    centre = (p0 + p1) / 2.0
    extents = np.array([length + extend_a + extend_b, width, height])
    return centre, rot, extents


def chamber_box(spec: NetworkSpec, index: int) -> tuple[np.ndarray, np.ndarray]:
    """(min (3,), max (3,)) of chamber `index`: centred on its node, floor at the tallest tunnel's floor."""
    chamber = spec.chambers[index]
    p = node_array(spec, chamber.at)
    heights = [t.height_m for t in spec.tunnels if chamber.at in (t.start, t.end)]
    size = np.asarray(chamber.size_m, dtype=np.float64)
    floor = p[2] - (max(heights) / 2.0 if heights else size[2] / 2.0)
    lo = np.array([p[0] - size[0] / 2, p[1] - size[1] / 2, floor])
    return lo, lo + size


def tunnel_boxes(
    spec: NetworkSpec, bounds: tuple[np.ndarray, np.ndarray] | None
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The oriented boxes (centre, rotation, extents) of every tunnel, portals extended past the bounds."""
    boxes = []
    for t in spec.tunnels:
        a, b = node_array(spec, t.start), node_array(spec, t.end)
        over = max(t.width_m, t.height_m) + PORTAL_OVERSHOOT_M
        ext_a = over if _on_or_outside(a, bounds) else t.width_m / 2.0
        ext_b = over if _on_or_outside(b, bounds) else t.width_m / 2.0
        boxes.append(tunnel_box(a, b, t.width_m, t.height_m, ext_a, ext_b))
    return boxes


def point_in_network(spec: NetworkSpec, points: np.ndarray, bounds=None, margin_m: float = 0.0) -> np.ndarray:
    """(n,) bool: which (n, 3) points lie inside a tunnel or chamber box (shrunk by `margin_m`), before
    roughness. Used to tell a start in rock from a start in the tunnels."""
    p = np.atleast_2d(np.asarray(points, dtype=np.float64))
    inside = np.zeros(len(p), dtype=bool)
    for centre, rot, extents in tunnel_boxes(spec, bounds):
        local = (p - centre) @ rot
        inside |= np.all(np.abs(local) <= extents / 2.0 - margin_m, axis=1)
    for i in range(len(spec.chambers)):
        lo, hi = chamber_box(spec, i)
        inside |= np.all((p >= lo + margin_m) & (p <= hi - margin_m), axis=1)
    return inside


def _manifold_box(centre: np.ndarray, rot: np.ndarray, extents: np.ndarray) -> Manifold:
    cube = Manifold.cube(tuple(float(e) for e in extents), center=True)
    matrix = np.column_stack([rot, centre]).astype(np.float64)
    return cube.transform(matrix.tolist())


def _wall_noise(points: np.ndarray, seed: int) -> np.ndarray:
    """(n,) smooth noise in [-1, 1]: a sum of seeded random plane waves with 1.5-6 m wavelengths."""
    rng = np.random.default_rng(seed)
    n_waves = 12
    dirs = rng.normal(size=(n_waves, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    wavelengths = rng.uniform(1.5, 6.0, size=n_waves)
    phases = rng.uniform(0.0, 2 * np.pi, size=n_waves)
    k = dirs * (2 * np.pi / wavelengths)[:, None]
    waves = np.sin(points @ k.T + phases)
    return np.clip(waves.sum(axis=1) / np.sqrt(n_waves / 2.0) / 2.0, -1.0, 1.0)


def _cut_planes(union: Manifold, bounds: tuple[np.ndarray, np.ndarray]) -> list[tuple[int, float]]:
    """The bound planes (axis, value) the solid crosses: those are cut, and their caps removed."""
    box = np.asarray(union.bounding_box(), dtype=np.float64)
    lo_s, hi_s = box[:3], box[3:]
    lo, hi = bounds
    planes = [(axis, float(lo[axis])) for axis in range(3) if lo_s[axis] < lo[axis] - 1e-9]
    planes += [(axis, float(hi[axis])) for axis in range(3) if hi_s[axis] > hi[axis] + 1e-9]
    return planes


def _drop_caps(vertices: np.ndarray, faces: np.ndarray, planes: list[tuple[int, float]]) -> np.ndarray:
    """Faces without those lying in a cut plane: the portals open to the outside."""
    keep = np.ones(len(faces), dtype=bool)
    for axis, value in planes:
        on_plane = np.abs(vertices[:, axis] - value) < 1e-5
        keep &= ~np.all(on_plane[faces], axis=1)
    return faces[keep]


def mesh_network(
    spec: NetworkSpec, bounds: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Mesh `spec`: (vertices (n, 3) float64 metres, faces (m, 3) int64). Deterministic per spec."""
    solids = [_manifold_box(c, r, e) for c, r, e in tunnel_boxes(spec, bounds)]
    for i in range(len(spec.chambers)):
        lo, hi = chamber_box(spec, i)
        solids.append(_manifold_box((lo + hi) / 2.0, np.eye(3), hi - lo))
    union = Manifold.batch_boolean(solids, OpType.Add) if len(solids) > 1 else solids[0]
    planes = _cut_planes(union, bounds) if bounds is not None else []
    if planes and bounds is not None:
        lo, hi = bounds
        union = union ^ _manifold_box((lo + hi) / 2.0, np.eye(3), hi - lo)
    union = union.refine_to_length(EDGE_M)
    out = union.to_mesh64() if hasattr(union, "to_mesh64") else union.to_mesh()
    vertices = np.asarray(out.vert_properties, dtype=np.float64)[:, :3]
    faces = np.asarray(out.tri_verts, dtype=np.int64)
    mesh = trimesh.Trimesh(vertices, _drop_caps(vertices, faces, planes), process=True)
    if spec.roughness_m > 0:
        offsets = _wall_noise(mesh.vertices, spec.seed) * spec.roughness_m
        moved = mesh.vertices + mesh.vertex_normals * offsets[:, None]
        mesh = trimesh.Trimesh(moved, mesh.faces, process=False)
    log.debug("meshed network: %d tunnels, %d chambers -> %d triangles", len(spec.tunnels),
              len(spec.chambers), len(mesh.faces))
    # Vertices at float32 precision: the mesh cache keeps them as a float32 PLY, and a fresh mesh must be
    # the same as a cached one to the bit, or a mission's rays (and so its flight) would depend on
    # whether the cache was warm (they did: up to 4.5e-7 m apart, and a pinned mission flew another way).
    vertices = np.asarray(mesh.vertices, dtype=np.float32).astype(np.float64)
    return vertices, np.asarray(mesh.faces, dtype=np.int64)
