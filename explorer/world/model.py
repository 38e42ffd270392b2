"""The world model: everything the drone knows of the space it explores, built only from what its
sensors gave it. The occupancy map and its frontiers, the regions segmented from them, the hazards
its camera and gas detector sensed, the wall returns, where it sensed from, and the semantic network
of regions the reasoner works on."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from explorer.common.scan import Scan
from explorer.knowledge import SemanticGraph
from explorer.log import get_logger
from explorer.mapping import FrontierTracker, SurfaceMemory, VoxelMap
from explorer.regions import RegionParams, RegionTracker
from explorer.world.hazards import HazardMemory
from explorer.world.no_go import NoGoZones
from explorer.world.sensing import ClosestApproach, ScanOrigins

log = get_logger(__name__)


@dataclass(frozen=True)
class WorldParams:
    """hazard_cell_m: the size of a sensed hazard's cells. hazard_min_margin_m / hazard_extra_margin_m:
    the no-fly margin kept from every sensed hazard cell, max(min, robot radius + extra) (a 0.3 m
    drone keeps 0.8 m). scan_origin_spacing_m: the places scanned from are kept this far apart."""

    hazard_cell_m: float = 0.4
    hazard_min_margin_m: float = 0.8
    hazard_extra_margin_m: float = 0.5
    scan_origin_spacing_m: float = 0.25

    def hazard_margin_m(self, robot_radius_m: float) -> float:
        return max(self.hazard_min_margin_m, robot_radius_m + self.hazard_extra_margin_m)


@dataclass
class WorldModel:
    """vmap: the occupancy map; frontiers: its frontier clusters (kept incrementally); surfaces: which
    voxels ever held a return (the wall's skin, where a frontier is no opening); regions: EvalRgn's
    regions and entrances; hazards: what the sensors reported, the basis of the no-fly zones;
    scan_origins: where the drone scanned from; approach: how close its sensors came to each region;
    graph: the semantic network (None until the start region is known); segmented_at: the map's key
    when the regions were last segmented (see `map_key`); no_go: the operator's no-go boxes (the
    operator's knowledge, not the sensors': where the drone must not go)."""

    vmap: VoxelMap
    frontiers: FrontierTracker
    surfaces: SurfaceMemory
    regions: RegionTracker
    hazards: HazardMemory
    scan_origins: ScanOrigins
    approach: ClosestApproach = field(default_factory=ClosestApproach)
    graph: SemanticGraph | None = None
    segmented_at: tuple = ()
    no_go: NoGoZones = field(default_factory=NoGoZones)

    @classmethod
    def create(cls, vmap: VoxelMap, robot_radius_m: float, sensor_range_m: float,
               params: WorldParams | None = None, region_params: RegionParams | None = None) -> WorldModel:
        """An empty world model over `vmap` for a drone of `robot_radius_m` with a camera of
        `sensor_range_m` (metres)."""
        params = params or WorldParams()
        return cls(vmap=vmap, frontiers=FrontierTracker(vmap), surfaces=SurfaceMemory.for_map(vmap),
                   regions=RegionTracker(vmap, robot_radius_m, sensor_range_m, region_params),
                   hazards=HazardMemory(cell_m=params.hazard_cell_m,
                                        margin_m=params.hazard_margin_m(robot_radius_m)),
                   scan_origins=ScanOrigins(params.scan_origin_spacing_m), no_go=NoGoZones(robot_radius_m))

    def note_scan(self, scan: Scan) -> None:
        """What a fused scan tells beyond occupancy: its returns mark the voxels of the walls' skin
        (frontiers there are not openings), its origin is a place sensed from, and the hazards it
        sensed go into the hazard memory (the no-fly zones the planner sees from its next check on)."""
        self.surfaces.note_returns(scan.endpoints, scan.hit)
        self.scan_origins.add(np.asarray(scan.origin, dtype=np.float64))
        if scan.observations:
            added = self.hazards.add(scan.observations)
            if added:
                log.info("sensed %s: %d new hazard cells", ", ".join(sorted({o.value for o in scan.observations})),
                         added)

    def map_key(self) -> tuple:
        """What must change for a new segmentation to find something new: the map's voxel counts and the
        frontiers set aside (PathNotFound)."""
        return (self.vmap.free_voxel_count, self.vmap.occupied_voxel_count, len(self.frontiers.excluded_ids))
