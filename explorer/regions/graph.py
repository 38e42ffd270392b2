"""What a region tracker knows between two updates, with the ids that stay stable across them: the
regions, the entrances between them and which pairs are connected, the unexplored regions that stand
behind openings, and which label of the current segmentation each id holds; and how one region is
merged into another (a loop closing, an unexplored region resolved into a known one).

Ids: regions "rgn<n>" and entrances "ent<n>", numbered in the order they were first made; the lower
number is the older region, which survives a merge.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from explorer.regions.openings import Opening
from explorer.regions.types import Entrance, Region, RegionUpdate


@dataclass
class Placeholder:
    """An unexplored region seen only through its opening; `parent` the region it was seen from."""

    id: str
    parent: str
    opening: Opening
    entrance_id: str
    time_s: float


def id_number(rid: str) -> int:
    """The number of a region id ("rgn12" -> 12): the order in which regions were made."""
    return int(rid[3:])


@dataclass
class RegionGraph:
    """The regions and entrances by id, `connections` the pairs of region ids an entrance joins,
    `placeholders` the unexplored regions (each also in `regions`, `known` False), `label_ids` the
    region id of each label of the current segmentation, `pair_entrance` the entrance id each pair
    of regions was given when it was first connected (kept, so that the id stays the same)."""

    regions: dict[str, Region] = field(default_factory=dict)
    entrances: dict[str, Entrance] = field(default_factory=dict)
    connections: set[frozenset[str]] = field(default_factory=set)
    placeholders: dict[str, Placeholder] = field(default_factory=dict)
    label_ids: dict[int, str] = field(default_factory=dict)
    pair_entrance: dict[frozenset[str], str] = field(default_factory=dict)
    next_region: int = 1
    next_entrance: int = 1

    def new_region_id(self) -> str:
        rid = f"rgn{self.next_region}"
        self.next_region += 1
        return rid

    def new_entrance_id(self) -> str:
        eid = f"ent{self.next_entrance}"
        self.next_entrance += 1
        return eid

    def entrance_id_of(self, pair: frozenset[str]) -> str:
        """The entrance id of the pair of regions, a new one the first time the pair is connected."""
        eid = self.pair_entrance.get(pair)
        if eid is None:
            eid = self.new_entrance_id()
            self.pair_entrance[pair] = eid
        return eid

    def merge(self, old: str, kept: str, result: RegionUpdate) -> None:
        """Region `old` is the same space as `kept`: drop it, move its connections over."""
        result.merged.append((old, kept))
        self.regions.pop(old, None)
        self.placeholders.pop(old, None)
        self.connections = {frozenset(kept if r == old else r for r in c) for c in self.connections}
        self.connections = {c for c in self.connections if len(c) == 2}
        for ph in self.placeholders.values():
            if ph.parent == old:
                ph.parent = kept
        for n, rid in list(self.label_ids.items()):
            if rid == old:
                self.label_ids[n] = kept
