"""The unexplored regions of a RegionTracker: openings seen from a region (NewEntry's first sight of
what lies behind a frontier) stand for a region until the space behind them is seen, and the caches
of the openings' geometry. A mixin of `RegionTracker` (it reads and writes the tracker's state)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from explorer.log import get_logger
from explorer.mapping.region_openings import Opening, opening_width
from explorer.mapping.region_types import Entrance, Region, RegionType, RegionUpdate, Shape
from explorer.mapping.states import FREE, OCCUPIED

if TYPE_CHECKING:
    from explorer.mapping.region_cache import ChangeMap
    from explorer.mapping.regions import RegionParams

log = get_logger(__name__)


@dataclass
class _Placeholder:
    """An unexplored region seen only through its opening; `parent` the region it was seen from."""

    id: str
    parent: str
    opening: Opening
    entrance_id: str
    time_s: float


class UnexploredMixin:
    """Placeholder bookkeeping of `RegionTracker` (see its module docstring).

    The annotations below declare (for the type checker only) the tracker state this mixin reads and
    writes; `RegionTracker.__init__` / `update` set them. `_geometry_cache` / `_geometry_seen` map a
    cluster key to its opening width (float, metres); the direction is cheap (compiled) and not
    cached."""

    vmap: Any  # the VoxelMap contract
    params: RegionParams
    regions: dict[str, Region]
    entrances: dict[str, Entrance]
    connections: set[frozenset[str]]
    _next_entrance: int
    _placeholders: dict[str, _Placeholder]
    _label_ids: dict[int, str]
    _changes: ChangeMap
    _geometry_cache: dict[tuple, float | np.ndarray]
    _geometry_seen: dict[tuple, float | np.ndarray]

    if TYPE_CHECKING:  # provided by RegionTracker
        def region_at(self, point: np.ndarray) -> str | None: ...
        def _label_at(self, points: np.ndarray, search: int = 0) -> np.ndarray: ...
        def _new_id(self) -> str: ...
        def _merge(self, old: str, kept: str, result: RegionUpdate) -> None: ...

    def _resolve_placeholders(self, result: RegionUpdate) -> None:
        """An unexplored region whose probe is now seen becomes the region there (or merges into it);
        when the probe turned out to be rock, the opening was none and it goes."""
        for ph in sorted(self._placeholders.values(), key=lambda p: _id_number(p.id)):
            state = int(self.vmap.states_at(ph.opening.probe[None])[0])
            if state == FREE:
                lab = int(self._label_at(ph.opening.probe[None], search=1)[0])
                if not lab:
                    continue
                target = self._label_ids.get(lab)
                if target is None:
                    self._label_ids[lab] = ph.id
                    self._placeholders.pop(ph.id)
                elif _id_number(ph.id) < _id_number(target) and target != ph.parent:
                    self._label_ids[lab] = ph.id
                    self._placeholders.pop(ph.id)
                    self._merge(target, ph.id, result)
                else:
                    self._merge(ph.id, target, result)
            elif state == OCCUPIED:
                self._merge(ph.id, ph.parent, result)

    def _attach_openings(self, openings: list[Opening], position: np.ndarray, time_s: float,
                         result: RegionUpdate) -> None:
        """Each opening updates the unexplored region it already stands for, or becomes a new one."""
        here = self.region_at(position)
        matched: set[str] = set()
        for o in openings:
            parent = self._label_ids.get(o.parent_label) if o.parent_label else here
            if parent is None:
                continue
            ph = self._matching_placeholder(o, parent)
            if ph is None:
                rid = self._new_id()
                eid = f"ent{self._next_entrance}"
                self._next_entrance += 1
                ph = _Placeholder(rid, parent, o, eid, time_s)
                self._placeholders[rid] = ph
                self.regions[rid] = Region(rid, RegionType.ENTRY, o.probe, o.probe, o.probe.copy(),
                                           o.probe.copy(), 0.0, known=False, discovered_time_s=time_s,
                                           shape=Shape.UNEXPLORED)
                result.added.append(rid)
                log.debug("new unexplored region %s behind %s (width %.2f m)", rid, parent, o.width_m)
            ph.opening, ph.parent = o, parent
            matched.add(ph.id)
            ent = Entrance(ph.entrance_id, o.position, o.width_m, (parent, ph.id))
            self.entrances[ent.id] = ent
            self.connections.add(frozenset((parent, ph.id)))
        for ph in sorted(self._placeholders.values(), key=lambda p: _id_number(p.id)):
            if ph.id not in matched:  # its frontier is gone or no longer an opening: nothing behind it
                self._merge(ph.id, ph.parent, result)
                self.entrances.pop(ph.entrance_id, None)
        for ph in self._placeholders.values():
            self.regions[ph.id].entrance_ids = [ph.entrance_id]
            parent_region = self.regions.get(ph.parent)
            if parent_region is not None and ph.entrance_id not in parent_region.entrance_ids:
                parent_region.entrance_ids.append(ph.entrance_id)

    def _matching_placeholder(self, o: Opening, parent: str) -> _Placeholder | None:
        best, best_d = None, self.params.placeholder_match_m
        for ph in self._placeholders.values():
            if set(ph.opening.cluster_ids) & set(o.cluster_ids) and ph.parent == parent:
                return ph
            d = float(np.linalg.norm(ph.opening.position - o.position))
            if d <= best_d:
                best, best_d = ph, d
        return best

    def _drop_dangling(self) -> None:
        """Entrances and connections only between regions that exist; an unexplored region whose
        parent went is attached to nothing and goes too."""
        for ph in list(self._placeholders.values()):
            if ph.parent not in self.regions:
                lab = int(self._label_at(ph.opening.position[None], search=1)[0])
                parent = self._label_ids.get(lab)
                if parent in self.regions and parent != ph.id:
                    ph.parent = parent
                    self.entrances[ph.entrance_id] = Entrance(ph.entrance_id, ph.opening.position,
                                                              ph.opening.width_m, (parent, ph.id))
                    self.connections.add(frozenset((parent, ph.id)))
                    self.regions[parent].entrance_ids.append(ph.entrance_id)
                    continue
                self._placeholders.pop(ph.id)
                self.regions.pop(ph.id, None)
        self.entrances = {k: e for k, e in self.entrances.items()
                          if all(r in self.regions for r in e.regions if r is not None)}
        self.connections = {c for c in self.connections if all(r in self.regions for r in c)}
        for r in self.regions.values():
            r.entrance_ids = [e for e in r.entrance_ids if e in self.entrances]

    def _cached_geometry(self, fine: np.ndarray, lo: np.ndarray, voxels: np.ndarray, resolution_m: float,
                         margin_vox: int) -> float:
        """`opening_width`, reused for a cluster seen before when nothing changed near it."""
        key = (len(voxels), tuple(voxels[0]), tuple(voxels[-1]), tuple(voxels.sum(axis=0)))
        vlo, vhi = voxels.min(axis=0) - lo, voxels.max(axis=0) - lo
        centre = (vlo + vhi) / 2.0
        reach = (margin_vox + 1) * resolution_m + 0.5 * float(np.linalg.norm(vhi - vlo)) * resolution_m
        hit = self._geometry_cache.get(key)
        if hit is not None and not self._changes.changed_near(centre[None], reach)[0]:
            self._geometry_seen[key] = hit
            return cast(float, hit)
        out = opening_width(fine, lo, voxels, resolution_m, margin_vox)
        self._geometry_seen[key] = out
        return out


def _id_number(rid: str) -> int:
    return int(rid[3:])
