"""Split large open spaces (chambers, voids, caverns) into pieces the reasoner can use.

A cave's cavern or a lava tube's hall is one chamber to the segmentation: nothing narrows inside it,
so it has no entrances to cut at. Left whole it is one region of thousands of cubic metres, and the
reasoner reads one gas value, one vision value and one "explored" for all of it: a hazard sensed at
one end closes the other end too, and its far openings look like the region's own. A chamber longer
than a tile along any axis is therefore cut by a grid of tiles fixed to the map (so a piece keeps its
place, and its region id, as the chamber grows), each tile's part of it a region of its own; slivers
at a tile's corner join the piece they touch most. The tile's edge is the sensor's range: a piece
then fits within what one viewpoint at its middle sees (half the diagonal of a 10 m tile is 8.7 m).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from explorer.regions.types import Shape

_CONN26 = np.ones((3, 3, 3), bool)


def split_chambers(labels: np.ndarray, shapes: list[Shape], tile_vox: int, grid_offset: np.ndarray,
                   min_piece_vox: int) -> int:
    """Cut every CHAMBER label of `labels` ((nx, ny, nz) int32, 1..len(shapes), edited in place)
    that spans more than `tile_vox` voxels along an axis at the tiles of that edge (the tile of voxel
    i is (i + grid_offset) // tile_vox, `grid_offset` (3,) the grid's index in the map's grid). Each
    connected part of a tile becomes a label appended to `shapes` (CHAMBER), except the largest part,
    which keeps the label; parts under `min_piece_vox` voxels join the neighbouring part of the same
    chamber they touch most. Returns how many labels were added."""
    if tile_vox <= 0:
        return 0
    offset = np.asarray(grid_offset, np.int64).reshape(3)
    added = 0
    objs = ndimage.find_objects(labels, max_label=len(shapes))
    for k, sl in enumerate(objs, start=1):
        if sl is None or shapes[k - 1] != Shape.CHAMBER:
            continue
        if max(s.stop - s.start for s in sl) <= tile_vox:
            continue
        start = np.array([s.start for s in sl], np.int64)
        mine = labels[sl] == k
        pieces = _tile_pieces(mine, start + offset, tile_vox)
        _absorb_slivers(pieces, min_piece_vox)
        ids, counts = np.unique(pieces[pieces > 0], return_counts=True)
        if len(ids) < 2:
            continue
        order = ids[np.argsort(-counts, kind="stable")]
        relabel = np.zeros(int(ids.max()) + 1, np.int32)  # piece -> label: the largest keeps k
        relabel[order[0]] = k
        for piece in order[1:]:
            shapes.append(Shape.CHAMBER)
            relabel[piece] = len(shapes)
            added += 1
        win = labels[sl]
        inside = pieces > 0
        win[inside] = relabel[pieces[inside]]
    return added


def _tile_pieces(mask: np.ndarray, origin: np.ndarray, tile_vox: int) -> np.ndarray:
    """(shape of mask) int32: the connected parts (26-connected) of `mask` within each tile, numbered
    from 1; `origin` (3,) is mask[0, 0, 0]'s index in the tiled grid."""
    out = np.zeros(mask.shape, np.int32)
    first = [(-o) % tile_vox for o in origin.tolist()]  # where the first whole tile starts, per axis
    cuts = [sorted({0, n, *range(f, n, tile_vox)}) for f, n in zip(first, mask.shape, strict=True)]
    n = 0
    for x0, x1 in zip(cuts[0][:-1], cuts[0][1:], strict=True):
        for y0, y1 in zip(cuts[1][:-1], cuts[1][1:], strict=True):
            for z0, z1 in zip(cuts[2][:-1], cuts[2][1:], strict=True):
                tile = mask[x0:x1, y0:y1, z0:z1]
                if not tile.any():
                    continue
                comp, m = ndimage.label(tile, structure=_CONN26)
                view = out[x0:x1, y0:y1, z0:z1]
                view[comp > 0] = comp[comp > 0] + n
                n += m
    return out


def _absorb_slivers(pieces: np.ndarray, min_piece_vox: int) -> None:
    """Give each piece under `min_piece_vox` voxels to the neighbouring piece it touches most (26
    neighbours), smallest first, until none is left that has a neighbour.

    Each piece is looked at in its own bounding box grown by a voxel (where all its neighbours lie),
    not in the whole chamber's: a lava tube's hall had dozens of slivers in a box of 10^5-10^6 voxels,
    and dilating the whole box once per sliver took a third of its mission's compute. A piece that
    absorbed another keeps the union of both boxes."""
    boxes = {k + 1: sl for k, sl in enumerate(ndimage.find_objects(pieces)) if sl is not None}
    while True:
        ids, counts = np.unique(pieces[pieces > 0], return_counts=True)
        small = [(c, i) for i, c in zip(ids.tolist(), counts.tolist(), strict=True) if c < min_piece_vox]
        if not small or len(ids) < 2:
            return
        moved = False
        for _, piece in sorted(small):
            window = _grown(boxes[piece], pieces.shape)
            view = pieces[window]
            mask = view == piece
            ring = ndimage.binary_dilation(mask, structure=_CONN26) & ~mask & (view > 0)
            touching = view[ring]
            if len(touching):
                into = int(np.bincount(touching).argmax())
                view[mask] = into
                boxes[into] = _union(boxes[into], boxes.pop(piece))
                moved = True
        if not moved:
            return


def _grown(box: tuple[slice, ...], shape: tuple[int, ...]) -> tuple[slice, ...]:
    """`box` grown by one voxel on every side, within `shape`."""
    return tuple(slice(max(s.start - 1, 0), min(s.stop + 1, n)) for s, n in zip(box, shape, strict=True))


def _union(a: tuple[slice, ...], b: tuple[slice, ...]) -> tuple[slice, ...]:
    """The smallest box holding boxes `a` and `b`."""
    return tuple(slice(min(x.start, y.start), max(x.stop, y.stop)) for x, y in zip(a, b, strict=True))
