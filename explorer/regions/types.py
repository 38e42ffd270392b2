"""The records of the region layer: the paper's region types (EvalRgn's answer), the finer shapes, and
the regions, entrances and update reports a `RegionTracker` hands to other layers.

Tunnels, junctions and dead ends are ``branch`` regions (surrounded by walls within sensor range; a
junction is the paper's branch with multiple entry/exit points); open space is a ``void``; a region
that is seen only through its entrance, or that opens to the outside of the map, is an ``entry``
region.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np


class RegionType(Enum):
    """The paper's region types (EvalRgn)."""

    BRANCH = "branch"
    VOID = "void"
    ENTRY = "entry"


class Shape(Enum):
    """Finer shape of a point or region, from the number of free arcs on the ray ring."""

    DEAD_END = "dead_end"
    TUNNEL = "tunnel"
    JUNCTION = "junction"
    CHAMBER = "chamber"
    UNEXPLORED = "unexplored"


SHAPE_TYPE = {
    Shape.DEAD_END: RegionType.BRANCH,
    Shape.TUNNEL: RegionType.BRANCH,
    Shape.JUNCTION: RegionType.BRANCH,
    Shape.CHAMBER: RegionType.VOID,
    Shape.UNEXPLORED: RegionType.ENTRY,
}


@dataclass
class Entrance:
    """A constriction between two regions. `position`: (3,) float64, metres, world frame; `width_m`
    twice the clearance at the narrowest cross-section (the fSize of phi1); `regions` the ids on each
    side (the second is None while the far side is not a region yet)."""

    id: str
    position: np.ndarray
    width_m: float
    regions: tuple[str, str | None]


@dataclass
class Region:
    """One region of the explored (or, with `known` False, only glimpsed) space.

    seed/centroid/bbox_min/bbox_max: (3,) float64, metres, world frame. `volume_m3` the known free
    volume in it. `frontier_ids` the frontier clusters that belong to it at the last update. `shape`
    is the finer classification (tunnel, junction, chamber, ...), `touches_bounds` True when it runs
    out of the map's bounds (an exit to the outside)."""

    id: str
    type: RegionType
    seed: np.ndarray
    centroid: np.ndarray
    bbox_min: np.ndarray
    bbox_max: np.ndarray
    volume_m3: float
    entrance_ids: list[str] = field(default_factory=list)
    frontier_ids: list[int] = field(default_factory=list)
    known: bool = True
    discovered_time_s: float = 0.0
    shape: Shape = Shape.TUNNEL
    touches_bounds: bool = False


@dataclass
class RegionUpdate:
    """What one `RegionTracker.update` changed. `merged`: (old id -> kept id); `connections`: the
    region pairs connected for the first time by this update."""

    added: list[str] = field(default_factory=list)
    updated: list[str] = field(default_factory=list)
    merged: list[tuple[str, str]] = field(default_factory=list)
    connections: list[tuple[str, str]] = field(default_factory=list)
