"""The planner's validity with the drone's no-fly zones: a state within the hazard memory's margin of
a sensed hazard is invalid, exactly like one too close to a wall, and so is one within the drone's
radius of an operator's no-go box."""

from __future__ import annotations

import numpy as np

from explorer.planning.validity import ValidityChecker
from explorer.world import HazardMemory, NoGoZones


class HazardAwareValidity(ValidityChecker):
    """`base`'s validity less the states within `hazards.margin_m` of a sensed hazard cell and those
    within `no_go.margin_m` of an operator's no-go box."""

    def __init__(self, base: ValidityChecker, hazards: HazardMemory, no_go: NoGoZones | None = None) -> None:
        super().__init__(base.vmap, base.robot_radius_m, base.safety_margin_m, base.discretisation_allowance_m)
        self.hazards = hazards
        self.no_go = no_go if no_go is not None else NoGoZones()

    def is_valid(self, points: np.ndarray) -> np.ndarray:
        valid = super().is_valid(points)
        if not self.no_go.empty and valid.any():
            valid = valid & ~self.no_go.too_close(points)
        if self.hazards.empty or not valid.any():
            return valid
        return valid & ~self.hazards.too_close(np.atleast_2d(points))

    def cache_token(self) -> object:
        """Snapshots stay valid until a new hazard cell is sensed or a no-go box drawn (both are only
        ever added)."""
        if self.no_go.empty:
            return ("hazard-cells", self.hazards.cell_count)
        return ("hazard-cells", self.hazards.cell_count, "no-go", self.no_go.count)

    def restrict(self, lo: np.ndarray, hi: np.ndarray, clear: np.ndarray) -> np.ndarray:
        """`clear` less the voxels within the margin of a sensed hazard cell or of a no-go box (in place)."""
        mask = clear
        if not self.no_go.empty:
            sub = np.argwhere(mask)
            if len(sub):
                bad = sub[self.no_go.too_close(np.asarray(self.vmap.index_to_world(sub + lo)))]
                mask[bad[:, 0], bad[:, 1], bad[:, 2]] = False
        if self.hazards.empty:
            return mask
        cells, _ = self.hazards.cells()
        res = self.resolution_m
        reach = int(np.ceil((self.hazards.margin_m + self.hazards.cell_m) / res))
        idx, _ = self.vmap.world_to_index(cells)
        idx = np.asarray(idx, np.int64).reshape(-1, 3)
        # the valid voxels within `reach` of some cell, tested once each (not once per cell)
        a_all = np.maximum(idx - reach - lo, 0)
        b_all = np.minimum(idx + reach + 1 - lo, np.asarray(mask.shape))
        hits = np.flatnonzero(np.all(b_all > a_all, axis=1))
        if not len(hits):
            return mask
        near = np.zeros(mask.shape, bool)
        for a, b in zip(a_all[hits], b_all[hits], strict=True):
            near[a[0]:b[0], a[1]:b[1], a[2]:b[2]] = True
        sub = np.argwhere(mask & near)
        if len(sub):
            centres = np.asarray(self.vmap.index_to_world(sub + lo))
            bad = sub[self.hazards.too_close(centres)]
            mask[bad[:, 0], bad[:, 1], bad[:, 2]] = False
        return mask
