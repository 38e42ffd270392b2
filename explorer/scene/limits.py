"""What one scene may cost, checked before anything is meshed or allocated.

A scene file is small, but what it describes is not: a 142-byte network of one tunnel 2 km long and
20 m wide meshes into 1.7 million triangles, and its ground truth over the bounds is 100 million
voxels (6 GB). So the loader checks the cost a scene implies from its numbers alone (the bounds, the
tunnels' lengths and cross-sections, the sensor's angular resolution) and refuses, with the limit and
the field named, what no mission on this machine could fly. The defaults admit every bundled scene and
every scene `explorer scene generate --size large` writes (at most 354 m across, 1160 m of tunnels,
64 M ground-truth voxels, 240 k triangles, measured over seeds 0-59) with room to spare.

The rays of one scan are counted exactly as `explorer.sim.sensor` lays them out; a test holds the two
together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from explorer.scene import network as network_mesher
from explorer.scene.model import NetworkSpec, SensorSpec


@dataclass(frozen=True)
class SceneLimits:
    """The caps a scene is held to (docs/scene-format.md, "Limits", lists them).

    max_extent_m:          the longest side of the explored box (`bounds`, or without bounds the box
                           around the network or the mesh), metres.
    max_coordinate_m:      the largest absolute coordinate of any position, metres (float32 maps and
                           meshes lose centimetres beyond about 100 km).
    max_truth_voxels:      voxels of the ground-truth grid over that box at `truth_resolution_m` (the
                           mission's map resolution); about 20 bytes each while it is computed.
    truth_resolution_m:    the voxel size `max_truth_voxels` is counted at, metres.
    max_triangles:         wall triangles: a mesh file's as loaded, a network's estimated from its
                           wall area before meshing (and counted again after).
    max_tunnel_length_m:   the summed centre-line length of a network's tunnels, metres.
    max_network_items:     nodes, tunnels and chambers of a network, each.
    max_hazards:           hazard boxes.
    max_presets:           mission presets.
    max_rays_per_scan:     rays of one sensor frame (the default sensor casts 32,760).
    max_yaml_bytes:        size of the scene.yaml file itself.
    max_mesh_file_bytes:   size of a wall mesh file (a binary PLY of a million triangles is about 25 MB,
                           an OBJ about 60 MB).
    """

    max_extent_m: float = 500.0
    max_coordinate_m: float = 100_000.0
    max_truth_voxels: int = 80_000_000
    truth_resolution_m: float = 0.2
    max_triangles: int = 1_000_000
    max_tunnel_length_m: float = 3000.0
    max_network_items: int = 2000
    max_hazards: int = 256
    max_presets: int = 64
    max_rays_per_scan: int = 200_000
    max_yaml_bytes: int = 1024 * 1024
    max_mesh_file_bytes: int = 128 * 1024 * 1024


DEFAULT_LIMITS = SceneLimits()

# The mesher refines the walls to edges of about EDGE_M: an equilateral triangle of that edge covers
# sqrt(3)/4 EDGE_M^2 (0.088 m^2). Bundled and generated scenes have 10-14 triangles per m^2 of the wall
# area estimated below; this estimate gives 11.4.
_TRIANGLE_AREA_M2 = math.sqrt(3.0) / 4.0 * network_mesher.EDGE_M ** 2


def rays_per_scan(spec: SensorSpec) -> float:
    """Rays of one frame of `spec`, laid out as `explorer.sim.sensor.ray_directions` does (a float:
    inf when the resolution is so fine that the count does not fit)."""
    with np.errstate(over="ignore", divide="ignore"):
        if spec.h_fov_deg >= 360.0:
            n_h = max(1.0, round(360.0 / spec.h_res_deg)) if math.isfinite(360.0 / spec.h_res_deg) else math.inf
        else:
            ratio = spec.h_fov_deg / spec.h_res_deg
            n_h = max(1.0, round(ratio)) + 1 if math.isfinite(ratio) else math.inf
        ratio_v = 2 * (min(spec.v_fov_deg, 180.0) / 2) / spec.v_res_deg
        n_v = round(ratio_v) + 1 if math.isfinite(ratio_v) else math.inf
    return float(n_h) * float(n_v)


def truth_voxels(lo: np.ndarray, hi: np.ndarray, resolution_m: float) -> float:
    """Voxels of a grid of `resolution_m` over the box `lo`..`hi` ((3,) metres), as the ground truth
    lays it out (at least one per axis)."""
    cells = np.maximum(np.ceil((np.asarray(hi, float) - np.asarray(lo, float)) / resolution_m - 1e-9), 1.0)
    return float(np.prod(cells))


def network_box(spec: NetworkSpec) -> tuple[np.ndarray, np.ndarray]:
    """(min (3,), max (3,)): the box around every tunnel and chamber solid of `spec`, metres."""
    corners = []
    signs = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    for centre, rot, extents in network_mesher.tunnel_boxes(spec, None):
        corners.append(centre + (signs * extents) @ rot.T)
    for i in range(len(spec.chambers)):
        corners.extend(network_mesher.chamber_box(spec, i))
    points = np.vstack(corners)
    return points.min(axis=0), points.max(axis=0)


def tunnel_length_m(spec: NetworkSpec) -> float:
    """The summed centre-line length of the tunnels, metres."""
    return float(sum(np.linalg.norm(network_mesher.node_array(spec, t.end) - network_mesher.node_array(spec, t.start))
                     for t in spec.tunnels))


def estimated_triangles(spec: NetworkSpec) -> float:
    """Wall triangles `spec` meshes into, from the surface area of its tunnel and chamber boxes
    (overlaps at junctions counted twice), before any meshing."""
    area = 0.0
    for _, _, (length, width, height) in network_mesher.tunnel_boxes(spec, None):
        area += 2.0 * (length * width + length * height + width * height)
    for chamber in spec.chambers:
        x, y, z = chamber.size_m
        area += 2.0 * (x * y + y * z + x * z)
    return area / _TRIANGLE_AREA_M2
