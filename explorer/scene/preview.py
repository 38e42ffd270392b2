"""A top-view picture of a scene, to look at: wall footprint, a wall slice at start height, start,
hazards coloured by kind, portals, a legend and a scale bar. Uses matplotlib's Agg backend."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402
from scipy.sparse import coo_matrix  # noqa: E402
from scipy.sparse.csgraph import connected_components  # noqa: E402

from explorer.scene.model import Hazard, Scene  # noqa: E402

HAZARD_COLOURS = {
    "flammable": "#d62728", "notFlammable": "#ff9896", "fog": "#6baed6", "dust": "#b5835a",
    "smoke": "#7f7f7f", "dirt": "#8c8c3c", "clear": "#c7e9c0",
}


def hazard_kind(h: Hazard) -> str:
    """The label a hazard is drawn with: its gas if flammable, else its vision, else its gas."""
    if h.gas == "flammable" or h.vision is None:
        return h.gas or "clear"
    return h.vision


def slice_segments(vertices: np.ndarray, faces: np.ndarray, z: float) -> np.ndarray:
    """(k, 2, 2) xy segments where the triangles cross the plane at height `z`."""
    tri = vertices[faces]
    above = tri[:, :, 2] > z
    crossing = above.any(axis=1) & ~above.all(axis=1)
    tri, above = tri[crossing], above[crossing]
    segments = []
    for i, j in ((0, 1), (1, 2), (2, 0)):
        cut = above[:, i] != above[:, j]
        a, b = tri[:, i], tri[:, j]
        t = np.where(cut, (z - a[:, 2]) / np.where(cut, b[:, 2] - a[:, 2], 1.0), 0.0)
        segments.append((a + (b - a) * t[:, None])[:, :2])
        segments[-1][~cut] = np.nan
    pts = np.stack(segments, axis=1)  # (n, 3 edges, 2)
    valid = ~np.isnan(pts[:, :, 0])
    out = [p[v][:2] for p, v in zip(pts, valid, strict=True) if v.sum() >= 2]
    return np.asarray(out).reshape(-1, 2, 2)


def portal_centres(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(k, 3) centroids of the open boundary loops of the mesh: the openings to the outside."""
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    uniq, counts = np.unique(edges, axis=0, return_counts=True)
    boundary = uniq[counts == 1]
    if len(boundary) == 0:
        return np.zeros((0, 3))
    n = len(vertices)
    graph = coo_matrix((np.ones(len(boundary)), (boundary[:, 0], boundary[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    used = np.unique(boundary)
    return np.array([vertices[used[labels[used] == lab]].mean(axis=0) for lab in np.unique(labels[used])])


def render_preview(scene: Scene, path: str | Path, dpi: int = 120) -> Path:
    """Write the top view of `scene` as a PNG to `path`; returns the path."""
    path = Path(path)
    extent = scene.bounds_max - scene.bounds_min
    fig_w = 10.0
    fig, ax = plt.subplots(figsize=(fig_w, max(3.0, fig_w * extent[1] / max(extent[0], 1e-6)) + 1.0))
    tri = scene.vertices[scene.faces][:, :, :2]
    ax.add_collection(PolyCollection(tri, facecolors="#dddddd", edgecolors="none", zorder=1))
    segs = slice_segments(scene.vertices, scene.faces, float(scene.start[2]))
    ax.add_collection(LineCollection(list(segs), colors="black", linewidths=1.0, zorder=3))
    handles = [Patch(facecolor="#dddddd", label="wall footprint"),
               plt.Line2D([], [], color="black", label=f"walls at z = {scene.start[2]:.1f} m")]
    kinds_drawn = set()
    for h in scene.hazards:
        kind = hazard_kind(h)
        colour = HAZARD_COLOURS.get(kind, "#9467bd")
        ax.add_patch(Rectangle(tuple(h.box.min[:2]), *h.box.size[:2], facecolor=colour, alpha=0.45,
                               edgecolor=colour, zorder=2))
        ax.text(float(h.box.min[0]), float(h.box.min[1]), h.name, fontsize=7, va="bottom", zorder=5)
        if kind not in kinds_drawn:
            handles.append(Patch(facecolor=colour, alpha=0.45, label=f"hazard: {kind}"))
            kinds_drawn.add(kind)
    portals = portal_centres(scene.vertices, scene.faces)
    if len(portals):
        ax.scatter(portals[:, 0], portals[:, 1], marker="D", s=60, c="#2ca02c", zorder=6)
        handles.append(plt.Line2D([], [], marker="D", color="#2ca02c", ls="", label="portal (entry/exit)"))
    ax.scatter([scene.start[0]], [scene.start[1]], marker="*", s=220, c="#1f77b4", edgecolors="white",
               zorder=7)
    handles.append(plt.Line2D([], [], marker="*", color="#1f77b4", ls="", markersize=12,
                              label="start (home)"))
    lo, hi = scene.bounds_min, scene.bounds_max
    ax.add_patch(Rectangle(tuple(lo[:2]), *(hi - lo)[:2], fill=False, ls="--", edgecolor="#999999", zorder=2))
    bar = float(10 ** np.floor(np.log10(max(extent[0], 1.0) / 3)))
    y_bar = lo[1] - 0.04 * extent[1]
    ax.plot([lo[0], lo[0] + bar], [y_bar, y_bar], color="black", lw=3, zorder=8)
    ax.text(lo[0] + bar / 2, y_bar, f"{bar:g} m", ha="center", va="top", fontsize=8)
    ax.set_xlim(lo[0] - 0.03 * extent[0], hi[0] + 0.03 * extent[0])
    ax.set_ylim(lo[1] - 0.1 * extent[1], hi[1] + 0.03 * extent[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{scene.name}: {scene.description}" if scene.description else scene.name, fontsize=10)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
