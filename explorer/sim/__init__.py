"""The simulated world the drone lives in: its body (`Drone`), its 360 degree time-of-flight camera
and gas detector (`ToFSensor`) and how hazards degrade them (`hazards`); what a snapshot gives
(`Scan`, `HazardObservation`) is in `explorer.common`. `compute_ground_truth` / `GroundTruth` are for
scoring only: nothing the drone decides may read them."""

from explorer.sim.drone import Drone
from explorer.sim.ground_truth import GroundTruth, compute_ground_truth
from explorer.sim.hazards import (
    BACKSCATTER_MAX_DEPTH_M,
    BACKSCATTER_MIN_RANGE_M,
    DEFAULT_GAS_RANGE_M,
    MEDIA,
    Medium,
)
from explorer.sim.sensor import ToFSensor, ray_directions

__all__ = [
    "BACKSCATTER_MAX_DEPTH_M",
    "BACKSCATTER_MIN_RANGE_M",
    "DEFAULT_GAS_RANGE_M",
    "MEDIA",
    "Drone",
    "GroundTruth",
    "Medium",
    "ToFSensor",
    "compute_ground_truth",
    "ray_directions",
]
