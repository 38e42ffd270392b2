"""Meshing procedural networks: closed dead ends, open portals, bounded roughness, deterministic, cached."""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path

import numpy as np
import pytest
import trimesh

from explorer.scene import load_scene
from explorer.scene import loader as scene_loader
from explorer.scene.model import ChamberSpec, NetworkSpec, TunnelSpec
from explorer.scene.network import chamber_box, mesh_network, point_in_network

SPEC = NetworkSpec(seed=3, nodes={"a": (0, 0, 1.3), "b": (20, 0, 1.3), "c": (20, 12, 2.0)},
                   tunnels=(TunnelSpec("a", "b", 3.0, 2.6), TunnelSpec("b", "c", 3.0, 2.6)),
                   chambers=(ChamberSpec("c", (8, 6, 4)),), roughness_m=0.1)


def boundary_vertices(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    edges = trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
    return mesh.vertices[mesh.edges_sorted[edges].ravel()]


def test_closed_network_is_watertight_and_deterministic() -> None:
    v1, f1 = mesh_network(SPEC)
    v2, f2 = mesh_network(SPEC)
    np.testing.assert_array_equal(v1, v2)
    np.testing.assert_array_equal(f1, f2)
    assert trimesh.Trimesh(v1, f1, process=False).is_watertight
    edges = trimesh.Trimesh(v1, f1, process=False).edges_unique_length
    assert edges.max() < 1.0


def test_roughness_is_bounded_by_its_amplitude() -> None:
    smooth = NetworkSpec(SPEC.seed, SPEC.nodes, SPEC.tunnels, SPEC.chambers, roughness_m=0.0)
    vertices, _ = mesh_network(SPEC)
    inside_grown = point_in_network(smooth, vertices, margin_m=-0.1 - 1e-6)
    inside_shrunk = point_in_network(smooth, vertices, margin_m=0.1 + 1e-6)
    assert inside_grown.all() and not inside_shrunk.any()


def test_chamber_floor_is_level_with_the_tunnel_floor() -> None:
    lo, hi = chamber_box(SPEC, 0)
    np.testing.assert_allclose(lo, [16, 9, 2.0 - 1.3])
    np.testing.assert_allclose(hi - lo, [8, 6, 4])


def test_portal_is_open_at_the_bounds_only() -> None:
    scene = load_scene("corridor")
    open_edge = boundary_vertices(scene.vertices, scene.faces)
    assert len(open_edge) > 0
    np.testing.assert_allclose(open_edge[:, 0], 0.0, atol=1e-6)  # the portal at x = 0, nothing else open
    assert scene.vertices[:, 0].max() == pytest.approx(16.25, abs=0.01)  # dead end closed beyond its node


def test_mine_has_three_portals() -> None:
    scene = load_scene("mine")
    pts = boundary_vertices(scene.vertices, scene.faces)
    on = {("x", 0.0): np.isclose(pts[:, 0], 0), ("x", 60.0): np.isclose(pts[:, 0], 60),
          ("y", 30.0): np.isclose(pts[:, 1], 30)}
    assert all(mask.any() for mask in on.values())
    assert np.logical_or.reduce(list(on.values())).all()


def test_mesh_cache_file_is_written_and_reused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("EXPLORER_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(scene_loader, "_MESH_MEMO", OrderedDict())
    v1, f1 = scene_loader.mesh_network_cached(SPEC, None)
    files = list(tmp_path.glob("meshes/network-*.ply"))
    assert len(files) == 1
    monkeypatch.setattr(scene_loader, "_MESH_MEMO", OrderedDict())
    v2, f2 = scene_loader.mesh_network_cached(SPEC, None)
    np.testing.assert_allclose(v1, v2, atol=1e-5)
    np.testing.assert_array_equal(f1, f2)
