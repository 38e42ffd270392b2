"""Scenes the sensor tests share (test set-up only)."""

from __future__ import annotations

import numpy as np
import trimesh

from explorer.scene.model import Hazard, Scene


def rough_tunnel(hazards: tuple[Hazard, ...] = (), name: str = "rough-tunnel") -> Scene:
    """A rough 24 m x 3 m x 2.6 m tunnel along x (4 cm wall noise, fixed seed), with `hazards`."""
    mesh = trimesh.creation.box(extents=[24.0, 3.0, 2.6])
    mesh.apply_translation([12.0, 0.0, 1.3])
    mesh = mesh.subdivide_to_size(0.5)
    vertices = mesh.vertices + np.random.default_rng(1).normal(0.0, 0.04, mesh.vertices.shape)
    return Scene(name=name, description="", vertices=vertices, faces=np.asarray(mesh.faces),
                 start=np.array([1.0, 0.0, 1.3]), bounds_min=np.array([0.0, -1.5, 0.0]),
                 bounds_max=np.array([24.0, 1.5, 2.6]), hazards=hazards)
