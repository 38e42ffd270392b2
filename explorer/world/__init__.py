"""The drone's picture of the world, built only from its sensors: the occupancy map, frontiers,
regions, sensed hazards, wall returns, where it sensed from, and the semantic network (`WorldModel`).
Ground truth never enters here."""

from explorer.world.hazards import HazardMemory
from explorer.world.model import WorldModel, WorldParams
from explorer.world.no_go import NoGoBox, NoGoZones
from explorer.world.sensing import ClosestApproach, ScanOrigins

__all__ = ["ClosestApproach", "HazardMemory", "NoGoBox", "NoGoZones", "ScanOrigins", "WorldModel", "WorldParams"]
