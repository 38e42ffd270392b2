"""The robot's picture of the world: the occupancy map, its clearance, and frontier clusters.

Public API (other layers import from here):
"""

from explorer.mapping.frontiers import FrontierCluster, FrontierTracker
from explorer.mapping.region_types import Entrance, Region, RegionType, RegionUpdate, Shape
from explorer.mapping.regions import RegionParams, RegionTracker
from explorer.mapping.states import FREE, OCCUPIED, UNKNOWN
from explorer.mapping.voxel_map import MapUpdate, OccupancyParams, VoxelMap, add_merged_box

__all__ = [
    "Entrance",
    "Region",
    "RegionParams",
    "RegionTracker",
    "RegionType",
    "RegionUpdate",
    "Shape",
    "FREE",
    "OCCUPIED",
    "UNKNOWN",
    "FrontierCluster",
    "FrontierTracker",
    "MapUpdate",
    "OccupancyParams",
    "VoxelMap",
    "add_merged_box",
]
