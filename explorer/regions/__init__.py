"""Regions of the explored space (section III of the paper): the known free space cut into branches
(tunnels, junctions, dead ends), voids (chambers) and entries (space seen only through an opening, or
open to the outside), with stable ids, the entrances between them and their widths (fSize).

The entry is `RegionTracker`: `update(position, frontier_clusters, time_s)` after each map change,
then `regions`, `entrances`, `connections`, `region_at(point)`, `frontiers_of(region_id)`, and
`eval_region(point)`, the paper's EvalRgn (the type of the region at a point; off the regions, by a
ray ring cast there). Built on the occupancy map (explorer/mapping/), which knows nothing of regions.

Modules, in the order an update uses them:
- tracker.py: RegionTracker, RegionParams (one update, step by step; region ids carried over);
- segment.py: the segmentation of a dense state grid into regions and their interfaces, built from
  grids.py (coarsening, clearance, widths, geodesic nearest seeds, labelling) and segment_kernels.py
  (compiled equivalents of numpy / scipy expressions);
- rings.py: EvalRgn by ray casting: a point's shape from the free arcs of a horizontal ray ring;
- changes.py: where the map changed since the last update (what the update may reuse);
- labels.py: the segmentation's label grid at points, per label, on the fine map;
- graph.py: RegionGraph, what the tracker knows between updates (regions, entrances, connections,
  ids) and how regions merge;
- entrances.py: the entrances rebuilt from a segmentation, their widths measured on the fine map;
  bridges.py: connections the coarse grid cannot see;
- openings.py: frontier clusters that look out of the known space (NewEntry's first sight);
  unexplored.py: the unexplored regions that stand behind them until the space is seen;
- types.py: the records (Region, Entrance, RegionType, Shape, RegionUpdate).
"""

from explorer.regions.rings import RingParams
from explorer.regions.segment import SegmentParams
from explorer.regions.tracker import RegionParams, RegionTracker
from explorer.regions.types import Entrance, Region, RegionType, RegionUpdate, Shape

__all__ = [
    "Entrance",
    "Region",
    "RegionParams",
    "RegionTracker",
    "RegionType",
    "RegionUpdate",
    "RingParams",
    "SegmentParams",
    "Shape",
]
