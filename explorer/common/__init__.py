"""The bottom layer: the types every other layer shares and none of them owns. The mission's events,
what a snapshot of the sensors gives (`Scan`), the clocks, and the results the algorithms return.
Nothing here imports another part of the package."""

from explorer.common.clock import SimClock, compute_time
from explorer.common.events import EVENT_TYPES, Event
from explorer.common.results import ExploreResult, NavResult
from explorer.common.scan import HazardObservation, Scan

__all__ = ["EVENT_TYPES", "Event", "ExploreResult", "HazardObservation", "NavResult", "Scan", "SimClock",
           "compute_time"]
