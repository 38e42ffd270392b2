"""Diminishing returns: when exploring has stopped paying. The same test serves every strategy (per
region and per run of regions for `semantic`, per mission for the baselines); see ExploreParams."""

from __future__ import annotations

from explorer.common.clock import SimClock
from explorer.mission.policy import ExploreParams
from explorer.world import WorldModel


def known_volume_m3(world: WorldModel) -> float:
    """Observed volume of the drone's map; range noise flips voxels between free and occupied, so the
    gain of a flight is measured on free + occupied, which only grows when unknown space is seen."""
    return world.vmap.free_volume_m3 + world.vmap.occupied_volume_m3


class ProgressWatch:
    """Counts the flights (or regions) in a row that turned too little unknown space into known space.
    `stale_flights` in a row (and `stall_s` seconds without a gain) make it stalled, and so does a
    window of `stale_flights` flights that together gained less than `window_rate_m3_s` per second."""

    def __init__(self, world: WorldModel, clock: SimClock, params: ExploreParams, stale_flights: int,
                 stall_s: float = 0.0, window_rate_m3_s: float = 0.0) -> None:
        self.world = world
        self.clock = clock
        self.params = params
        self.stale_flights = stale_flights
        self.stall_s = stall_s
        self.window_rate_m3_s = window_rate_m3_s
        self.recent: list[tuple[float, float]] = []  # (gain m3, seconds) of the last stale_flights flights
        self.volume_m3 = known_volume_m3(world)
        self.since_s = clock.time_s
        self.last_gain_s = clock.time_s
        self.flights = 0

    @classmethod
    def for_region(cls, world: WorldModel, clock: SimClock, params: ExploreParams) -> ProgressWatch:
        return cls(world, clock, params, params.stale_flights, window_rate_m3_s=params.region_window_rate_m3_s)

    @classmethod
    def for_mission(cls, world: WorldModel, clock: SimClock, params: ExploreParams) -> ProgressWatch:
        return cls(world, clock, params, params.mission_stale_flights, params.mission_stall_s)

    def observe(self) -> float:
        """After a flight: counts it as stale or not; returns its gain, m3."""
        volume, now = known_volume_m3(self.world), self.clock.time_s
        gain = volume - self.volume_m3
        self.recent = [*self.recent, (gain, now - self.since_s)][-self.stale_flights:]
        if gain >= max(self.params.min_gain_m3, self.params.min_rate_m3_s * (now - self.since_s)):
            self.flights, self.last_gain_s = 0, now
        else:
            self.flights += 1
        self.volume_m3, self.since_s = volume, now
        return gain

    @property
    def stalled(self) -> bool:
        if self.window_rate_m3_s > 0 and len(self.recent) >= self.stale_flights:
            gain, seconds = (sum(v) for v in zip(*self.recent, strict=True))
            if gain < self.window_rate_m3_s * seconds:
                return True
        return self.flights >= self.stale_flights and self.clock.time_s - self.last_gain_s >= self.stall_s
