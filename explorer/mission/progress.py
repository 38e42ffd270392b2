"""Whether a flight was stale: it turned too little unknown space into known space, so the frontier
goal it flew to is no goal again (see ExploreParams)."""

from __future__ import annotations

from explorer.common.clock import SimClock
from explorer.mission.policy import ExploreParams
from explorer.world import WorldModel


def known_volume_m3(world: WorldModel) -> float:
    """Observed volume of the drone's map; range noise flips voxels between free and occupied, so the
    gain of a flight is measured on free + occupied, which only grows when unknown space is seen."""
    return world.vmap.free_volume_m3 + world.vmap.occupied_volume_m3


def stale(gain_m3: float, seconds: float, params: ExploreParams) -> bool:
    """Whether a flight of `seconds` that turned `gain_m3` of unknown space into known space was stale:
    less than min_gain_m3, or less than min_rate_m3_s per second it took."""
    return gain_m3 < max(params.min_gain_m3, params.min_rate_m3_s * seconds)


class FlightGain:
    """Measures one flight's gain: make it before the flight, read `stale()` after."""

    def __init__(self, world: WorldModel, clock: SimClock) -> None:
        self.world, self.clock = world, clock
        self.volume_m3, self.since_s = known_volume_m3(world), clock.time_s

    def stale(self, params: ExploreParams) -> bool:
        return stale(known_volume_m3(self.world) - self.volume_m3, self.clock.time_s - self.since_s, params)
