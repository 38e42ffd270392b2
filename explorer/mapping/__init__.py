"""The robot's picture of the world: the occupancy map (the paper's OctoMap: FusePC, ExpandMap), its
clearance, and the frontiers (FindFrontier). Regions are built on it, one layer up (explorer/regions/).

Public surface (other layers import from here, the rest is private to the package):
- `VoxelMap`, `OccupancyParams`, `MapUpdate`, the voxel states `UNKNOWN`, `FREE`, `OCCUPIED`, and
  `add_merged_box` (for consumers that defer work over several updates);
- `FrontierTracker`, `FrontierCluster`; `SurfaceMemory` (which frontier voxels are the skin of a wall);
- `squared_edt_kernel`, the exact distance transform the region code measures widths with.

Modules, from the bottom up:
- states.py: the voxel states; records.py: OccupancyParams, MapUpdate, add_merged_box;
- blocks.py: the block storage (layout, gather/scatter, look-ups); raywalk.py: Amanatides-Woo ray
  walks and the map's raycast; fusion_kernels.py: scan insertion; edt.py: the distance transform;
  clearance_kernels.py, frontier_kernels.py: the compiled halves of clearance.py and frontiers.py
  (every kernel numba, cached on disk);
- clearance.py: ClearanceField; ply_io.py: the PLY file format; voxel_map.py: VoxelMap;
- frontiers.py: FrontierTracker; frontier_surface.py: SurfaceMemory.
"""

from explorer.mapping.edt import squared_edt_kernel
from explorer.mapping.frontier_surface import SurfaceMemory
from explorer.mapping.frontiers import FrontierCluster, FrontierTracker
from explorer.mapping.records import MapUpdate, OccupancyParams, add_merged_box
from explorer.mapping.states import FREE, OCCUPIED, UNKNOWN
from explorer.mapping.voxel_map import VoxelMap

__all__ = [
    "FREE",
    "OCCUPIED",
    "UNKNOWN",
    "FrontierCluster",
    "FrontierTracker",
    "MapUpdate",
    "OccupancyParams",
    "SurfaceMemory",
    "VoxelMap",
    "add_merged_box",
    "squared_edt_kernel",
]
