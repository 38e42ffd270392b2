"""The unexplored regions: an opening seen from a region (NewEntry's first sight of what lies behind a
frontier) stands for a region, `known` False and of type entry, until the space behind it is seen.

It then resolves: into the new region there (which takes its id), or into a known region (merge);
when its probe turns out to be rock, or its opening is no longer seen (the frontier was a hole in a
wall, since seen), it merges back into the region it was seen from. Functions over the tracker's
`RegionGraph`, called by `RegionTracker.update` in this order: `resolve_placeholders` once the new
segmentation's labels have ids, `attach_openings` once the openings are found, `drop_dangling` last.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from explorer.log import get_logger
from explorer.mapping import FREE, OCCUPIED
from explorer.regions.graph import Placeholder, RegionGraph, id_number
from explorer.regions.openings import Opening
from explorer.regions.types import Entrance, Region, RegionType, RegionUpdate, Shape

log = get_logger(__name__)

# (points (n, 3) metres, search (coarse voxels)) -> (n,) labels of the current segmentation (see
# `RegionTracker._label_at`); map states at world points (`VoxelMap.states_at`)
LabelAt = Callable[[np.ndarray, int], np.ndarray]
StatesAt = Callable[[np.ndarray], np.ndarray]


def placeholder_at(graph: RegionGraph, point: np.ndarray, match_m: float) -> str | None:
    """The unexplored region whose opening or probe is nearest `point` ((3,) metres), within `match_m`."""
    best, best_d = None, match_m
    for ph in graph.placeholders.values():
        d = float(min(np.linalg.norm(ph.opening.probe - point), np.linalg.norm(ph.opening.position - point)))
        if d <= best_d:
            best, best_d = ph.id, d
    return best


def resolve_placeholders(graph: RegionGraph, states_at: StatesAt, label_at: LabelAt, result: RegionUpdate) -> None:
    """An unexplored region whose probe is now seen becomes the region there (or merges into it);
    when the probe turned out to be rock, the opening was none and it goes."""
    for ph in sorted(graph.placeholders.values(), key=lambda p: id_number(p.id)):
        state = int(states_at(ph.opening.probe[None])[0])
        if state == FREE:
            lab = int(label_at(ph.opening.probe[None], 1)[0])
            if not lab:
                continue
            target = graph.label_ids.get(lab)
            if target is None:
                graph.label_ids[lab] = ph.id
                graph.placeholders.pop(ph.id)
            elif id_number(ph.id) < id_number(target) and target != ph.parent:
                graph.label_ids[lab] = ph.id
                graph.placeholders.pop(ph.id)
                graph.merge(target, ph.id, result)
            else:
                graph.merge(ph.id, target, result)
        elif state == OCCUPIED:
            graph.merge(ph.id, ph.parent, result)


def attach_openings(graph: RegionGraph, openings: list[Opening], here: str | None, time_s: float, match_m: float,
                    result: RegionUpdate) -> None:
    """Each opening updates the unexplored region it already stands for, or becomes a new one. `here`:
    the region the robot is in (the parent of an opening outside every region); `match_m`: how near
    an opening must be to an unexplored region's to stand for it."""
    matched: set[str] = set()
    for o in openings:
        parent = graph.label_ids.get(o.parent_label) if o.parent_label else here
        if parent is None:
            continue
        ph = matching_placeholder(graph, o, parent, match_m)
        if ph is None:
            rid = graph.new_region_id()
            eid = graph.new_entrance_id()
            ph = Placeholder(rid, parent, o, eid, time_s)
            graph.placeholders[rid] = ph
            graph.regions[rid] = Region(rid, RegionType.ENTRY, o.probe, o.probe, o.probe.copy(),
                                        o.probe.copy(), 0.0, known=False, discovered_time_s=time_s,
                                        shape=Shape.UNEXPLORED)
            result.added.append(rid)
            log.debug("new unexplored region %s behind %s (width %.2f m)", rid, parent, o.width_m)
        ph.opening, ph.parent = o, parent
        matched.add(ph.id)
        ent = Entrance(ph.entrance_id, o.position, o.width_m, (parent, ph.id))
        graph.entrances[ent.id] = ent
        graph.connections.add(frozenset((parent, ph.id)))
    for ph in sorted(graph.placeholders.values(), key=lambda p: id_number(p.id)):
        if ph.id not in matched:  # its frontier is gone or no longer an opening: nothing behind it
            graph.merge(ph.id, ph.parent, result)
            graph.entrances.pop(ph.entrance_id, None)
    for ph in graph.placeholders.values():
        graph.regions[ph.id].entrance_ids = [ph.entrance_id]
        parent_region = graph.regions.get(ph.parent)
        if parent_region is not None and ph.entrance_id not in parent_region.entrance_ids:
            parent_region.entrance_ids.append(ph.entrance_id)


def matching_placeholder(graph: RegionGraph, o: Opening, parent: str, match_m: float) -> Placeholder | None:
    """The unexplored region that opening `o` stands for: one of `parent`'s that shares a frontier
    cluster with it, else the nearest (of any parent) within `match_m`; None when there is none."""
    best, best_d = None, match_m
    for ph in graph.placeholders.values():
        if set(ph.opening.cluster_ids) & set(o.cluster_ids) and ph.parent == parent:
            return ph
        d = float(np.linalg.norm(ph.opening.position - o.position))
        if d <= best_d:
            best, best_d = ph, d
    return best


def drop_dangling(graph: RegionGraph, label_at: LabelAt) -> None:
    """Entrances and connections only between regions that exist; an unexplored region whose
    parent went is attached to nothing and goes too."""
    for ph in list(graph.placeholders.values()):
        if ph.parent not in graph.regions:
            lab = int(label_at(ph.opening.position[None], 1)[0])
            parent = graph.label_ids.get(lab)
            if parent in graph.regions and parent != ph.id:
                ph.parent = parent
                graph.entrances[ph.entrance_id] = Entrance(ph.entrance_id, ph.opening.position,
                                                           ph.opening.width_m, (parent, ph.id))
                graph.connections.add(frozenset((parent, ph.id)))
                graph.regions[parent].entrance_ids.append(ph.entrance_id)
                continue
            graph.placeholders.pop(ph.id)
            graph.regions.pop(ph.id, None)
    graph.entrances = {k: e for k, e in graph.entrances.items()
                       if all(r in graph.regions for r in e.regions if r is not None)}
    graph.connections = {c for c in graph.connections if all(r in graph.regions for r in c)}
    for r in graph.regions.values():
        r.entrance_ids = [e for e in r.entrance_ids if e in graph.entrances]
