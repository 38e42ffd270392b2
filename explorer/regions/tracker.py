"""RegionTracker: regions of the explored space with stable ids, entrances and connections, and EvalRgn.

Every update segments the known free space on a coarse grid (segment.py), matches the new
segments to the regions it knew by voxel overlap (a region keeps its id; segments that cover two
known regions, a loop closing, merge into the older id), measures entrance widths on the fine map,
and turns frontier openings into unexplored regions (`known=False`, type `entry`) connected to the
region they were seen from (NewEntry; unexplored.py). An unexplored region resolves when the space
behind its opening is seen: into the new region there (which takes its id), or into a known region
(merge); when its opening is no longer seen (the frontier was a hole in a wall, since seen), it merges
back into the region it was seen from. What the tracker knows between updates is its `RegionGraph`
(graph.py); the entrances are rebuilt by entrances.py.

The update is incremental where that is exact enough (`RegionParams.incremental`, changes.py):
the fine states are compared with the previous update's, and the ray rings of ridge voxels, the
entrance widths and the opening widths are reused wherever nothing changed within their reach.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import cast

import numpy as np

from explorer.log import get_logger
from explorer.mapping import FREE
from explorer.regions.changes import ChangeMap, realign
from explorer.regions.entrances import EntranceWidths, rebuild_entrances
from explorer.regions.graph import RegionGraph, id_number
from explorer.regions.grids import window_around
from explorer.regions.labels import label_stats, labels_near
from explorer.regions.openings import OpeningWidths, find_openings
from explorer.regions.rings import eval_point
from explorer.regions.segment import Segmentation, SegmentParams, coarsen_with_counts, segment_states
from explorer.regions.types import SHAPE_TYPE, Entrance, Region, RegionType, RegionUpdate
from explorer.regions.unexplored import attach_openings, drop_dangling, placeholder_at, resolve_placeholders

log = get_logger(__name__)


@dataclass(frozen=True)
class RegionParams:
    """`coarse_factor`: the segmentation grid is this many map voxels per side (2 at 0.2 m = 0.4 m);
    openings narrower than `opening_min_width_m` are wall specks (holes the sensor left in a wall
    measure 0.4-0.6 m; nothing narrower than the drone, 0.6 m, could be flown through anyway);
    openings within `opening_merge_m` are one; the probe of an opening lies `probe_m` behind it; a
    placeholder matches an opening within `placeholder_match_m`. `incremental`: reuse ray rings,
    entrance widths and opening widths where the map did not change within their reach (False:
    recompute everything, the reference). The tracker cuts chambers at tiles of the sensor's range
    unless `segment.chamber_tile_m` says otherwise."""

    coarse_factor: int = 2
    segment: SegmentParams = field(default_factory=SegmentParams)
    opening_min_width_m: float = 0.6
    opening_merge_m: float = 2.5
    probe_m: float = 1.0
    placeholder_match_m: float = 2.5
    incremental: bool = True


class RegionTracker:
    """Regions of `vmap` (the VoxelMap contract) for a robot of `robot_radius_m`: `regions`,
    `entrances` and `connections` as of the last `update`; `eval_region` is EvalRgn."""

    def __init__(self, vmap, robot_radius_m: float, sensor_range_m: float,
                 params: RegionParams | None = None):
        self.vmap = vmap
        self.robot_radius_m = robot_radius_m
        self.sensor_range_m = sensor_range_m
        self.params = params or RegionParams()
        segment = self.params.segment
        self._segment_params = (segment if segment.chamber_tile_m is not None
                                else replace(segment, chamber_tile_m=float(sensor_range_m)))
        self._graph = RegionGraph()
        self._labels = np.zeros((0, 0, 0), np.int32)
        self._coarse = np.zeros((0, 0, 0), np.int8)
        self._clo = np.zeros(3, np.int64)  # coarse index of self._labels[0, 0, 0]
        self._clusters: dict[int, object] = {}
        self._cluster_region: dict[int, list[str]] = {}
        self._changes = ChangeMap(vmap.resolution_m)
        self._ridge_code = np.zeros((0, 0, 0), np.int8)
        self._ridge_open = np.zeros((0, 0, 0), np.float32)
        self._entrance_widths = EntranceWidths(self._changes, vmap.resolution_m, self.params.coarse_factor,
                                               self.params.segment.width_search_m, self.params.incremental)
        self._opening_widths = OpeningWidths(self._changes)
        self.last_stats: dict[str, int] = {}

    @property
    def regions(self) -> dict[str, Region]:
        """Every region by id, the unexplored ones (`known` False) included."""
        return self._graph.regions

    @property
    def entrances(self) -> dict[str, Entrance]:
        return self._graph.entrances

    @property
    def connections(self) -> set[frozenset[str]]:
        """The pairs of region ids an entrance joins."""
        return self._graph.connections

    # ------------------------------------------------------------------ queries
    def region_at(self, point: np.ndarray) -> str | None:
        """Id of the region containing `point` ((3,) metres), the nearest within one coarse voxel when
        it falls on a boundary voxel; an unexplored region when the point is behind its opening."""
        return self.regions_at(np.asarray(point, float).reshape(1, 3))[0]

    def regions_at(self, points: np.ndarray) -> list[str | None]:
        """`region_at` of each of the (n, 3) points (metres), with one label lookup for all of them (the
        hazard attribution asks for thousands of sensed cells at every region sync)."""
        pts = np.asarray(points, float).reshape(-1, 3)
        labs = self._label_at(pts, search=1)
        match_m = self.params.placeholder_match_m
        return [self._graph.label_ids.get(int(lab)) if lab else placeholder_at(self._graph, p, match_m)
                for lab, p in zip(labs, pts, strict=True)]

    def eval_region(self, point: np.ndarray) -> RegionType:
        """EvalRgn: the type of the region at `point`; off the regions, by a ray ring cast there."""
        rid = self.region_at(point)
        if rid is not None:
            return self.regions[rid].type
        cell = self._coarse_index(np.asarray(point, float).reshape(1, 3))[0] - self._clo
        if self._coarse.size == 0 or np.any(cell < 0) or np.any(cell >= self._coarse.shape):
            return RegionType.ENTRY
        if self._coarse[tuple(cell)] != FREE:
            return RegionType.ENTRY
        res = self.vmap.resolution_m * self.params.coarse_factor
        return SHAPE_TYPE[eval_point(self._coarse, cell, res, self.params.segment.ring)]

    def frontiers_of(self, region_id: str) -> list:
        """The frontier clusters (of the last update) that belong to `region_id`: those inside it and,
        for an unexplored region, those at its opening."""
        return [self._clusters[c] for c, rids in self._cluster_region.items() if region_id in rids]

    # ------------------------------------------------------------------ update
    def update(self, position: np.ndarray, clusters: list, time_s: float) -> RegionUpdate:
        """Re-segment the known space and carry the region ids over (see the module docstring).

        position: (3,) metres, the robot (its region is where openings are attached when a frontier
        sits outside every region); clusters: the current FrontierCluster list."""
        before = {rid: (r.volume_m3, len(r.entrance_ids), r.known) for rid, r in self.regions.items()}
        old_connections = set(self.connections)
        result = RegionUpdate()
        box = self._box()
        if box is None:
            return result
        lo, hi = box
        fine = self.vmap.dense_states(lo, hi)
        f = self.params.coarse_factor
        coarse, n_free, strict = coarsen_with_counts(fine, f)
        shape = np.asarray(self.vmap.shape)
        faces = np.stack([lo <= 0, hi >= shape - 1], axis=1)
        clo = lo // f
        reuse = None
        if self.params.incremental:
            self._changes.update(fine, lo)
            sp = self.params.segment
            reach = sp.ring.cast_range_m + sp.half_width_window_m + 2 * f * self.vmap.resolution_m
            reuse = (self._changes.far_grid(reach, f, coarse.shape),
                     realign(self._ridge_code, self._clo, clo, coarse.shape, 0),
                     realign(self._ridge_open, self._clo, clo, coarse.shape, 0.0))
        seg = segment_states(coarse, self.vmap.resolution_m * f, self._segment_params, faces, ring_reuse=reuse,
                             measure_widths=False, strict=strict, grid_offset=clo)
        assert seg.ridge_code is not None and seg.ridge_open is not None  # segment_states always sets them
        self.last_stats = {"rings_cast": seg.n_cast, "ridge": int((seg.ridge_code > 0).sum()),
                           "changed_voxels": self._changes.n_changed if reuse is not None else -1}
        ids = self._match(seg.labels, clo, result)
        self._labels, self._clo, self._coarse = seg.labels, clo, coarse
        self._ridge_code, self._ridge_open = seg.ridge_code, seg.ridge_open
        self._graph.label_ids = ids
        resolve_placeholders(self._graph, self.vmap.states_at, self._label_at, result)
        self._rebuild_regions(seg, n_free, fine, lo, time_s, result)
        geometry = self._opening_widths.measure if self.params.incremental else None
        self._opening_widths.start()
        openings = find_openings(clusters, fine, lo, self.vmap.resolution_m, np.asarray(self.vmap.origin),
                                 self._labels_of, self.vmap.states_at, self.params.opening_min_width_m,
                                 self.params.opening_merge_m, self.params.probe_m, axis_of=self._axis_of,
                                 geometry=geometry)
        self._opening_widths.finish()
        attach_openings(self._graph, openings, self.region_at(position), time_s, self.params.placeholder_match_m,
                        result)
        self._assign_clusters(clusters)
        drop_dangling(self._graph, self._label_at)
        for rid, r in self.regions.items():
            if rid in before and before[rid] != (r.volume_m3, len(r.entrance_ids), r.known):
                result.updated.append(rid)
        result.connections = sorted(cast("tuple[str, str]", tuple(sorted(c)))
                                    for c in self.connections - old_connections)
        return result

    # ------------------------------------------------------------------ internals
    def _box(self) -> tuple[np.ndarray, np.ndarray] | None:
        box = self.vmap.known_index_box()
        if box is None or box[0] is None:
            return None
        f = self.params.coarse_factor
        lo = np.maximum((np.asarray(box[0], np.int64) - 1) // f * f, 0)
        hi = np.minimum(np.asarray(box[1], np.int64) + 1, np.asarray(self.vmap.shape) - 1)
        if np.any(hi < lo):
            return None
        return lo, hi

    def _coarse_index(self, points: np.ndarray) -> np.ndarray:
        idx, _ = self.vmap.world_to_index(points)
        return np.asarray(idx, np.int64) // self.params.coarse_factor

    def _label_at(self, points: np.ndarray, search: int = 0) -> np.ndarray:
        """(n,) int32 labels at (n, 3) world points; 0 off every region, or, with `search`, the most
        common label within `search` coarse voxels."""
        out = np.zeros(len(points), np.int32)
        if self._labels.size == 0 or len(points) == 0:
            return out
        cells = self._coarse_index(points) - self._clo
        labels_near(self._labels, np.ascontiguousarray(cells, np.int64), int(search), out)
        return out

    def _axis_of(self, point: np.ndarray, radius_m: float = 3.0) -> np.ndarray | None:
        """Horizontal main axis ((3,) unit) of the region's free voxels within `radius_m` of `point`,
        None when they are not clearly elongated (a junction, a corner, a chamber)."""
        lab = int(self._label_at(point[None], search=1)[0])
        if not lab:
            return None
        f = self.params.coarse_factor
        res = self.vmap.resolution_m * f
        c = self._coarse_index(point[None])[0] - self._clo
        win = window_around(c.astype(float), radius_m, res, self._labels.shape)
        cells = np.argwhere(self._labels[win] == lab)[:, :2].astype(float)
        if len(cells) < 10:
            return None
        evals, evecs = np.linalg.eigh(np.cov(cells.T))
        if evals[1] < 2.5 * max(evals[0], 1e-9):
            return None
        return np.array([evecs[0, 1], evecs[1, 1], 0.0])

    def _labels_of(self, points: np.ndarray) -> np.ndarray:
        """Labels at opening centres: the region within 1.2 m (a frontier lies on the edge of the known
        space, often on voxels no region covers), so that an opening is attached to the region it
        looks out of rather than to wherever the robot is."""
        labs = self._label_at(points, search=1)
        miss = labs == 0
        if miss.any():
            labs[miss] = self._label_at(points[miss], search=3)
        return labs

    def _match(self, labels: np.ndarray, clo: np.ndarray, result: RegionUpdate) -> dict[int, str]:
        """Map the new labels to region ids by overlap with the previous label grid."""
        n_new = int(labels.max())
        ids: dict[int, str] = {}
        if self._labels.size and n_new:
            a = np.maximum(clo, self._clo)
            b = np.minimum(clo + labels.shape, self._clo + np.asarray(self._labels.shape))
            if np.all(b > a):
                new = labels[tuple(slice(x - c, y - c) for x, y, c in zip(a, b, clo, strict=True))]
                old = self._labels[tuple(slice(x - c, y - c)
                                         for x, y, c in zip(a, b, self._clo, strict=True))]
                both = (new > 0) & (old > 0)
                key = old[both].astype(np.int64) * (n_new + 1) + new[both]
                keys, counts = np.unique(key, return_counts=True)
                pairs = np.stack([keys // (n_new + 1), keys % (n_new + 1)])
                best_new: dict[int, tuple[int, int]] = {}
                for (o, n), k in zip(pairs.T.tolist(), counts.tolist(), strict=True):
                    if o not in best_new or k > best_new[o][1]:
                        best_new[o] = (n, k)
                claims: dict[int, list[str]] = {}
                for o, (n, _) in best_new.items():
                    if o in self._graph.label_ids:
                        claims.setdefault(n, []).append(self._graph.label_ids[o])
                for n, rids in claims.items():
                    rids.sort(key=id_number)
                    ids[n] = rids[0]
                    for other in rids[1:]:
                        self._graph.merge(other, rids[0], result)
        vanished = set(self._graph.label_ids.values()) - set(ids.values())
        for rid in vanished:
            if rid in self.regions and rid not in dict(result.merged):
                self.regions.pop(rid)
                log.debug("region %s vanished", rid)
        return ids

    def _rebuild_regions(self, seg: Segmentation, n_free: np.ndarray, fine: np.ndarray, lo: np.ndarray,
                         time_s: float, result: RegionUpdate) -> None:
        """Region records from the coarse labels: volume = the free map voxels under each label
        (`n_free`: free sub-voxels per coarse voxel), centroid their mean, seed the clearest voxel."""
        f = self.params.coarse_factor
        res = self.vmap.resolution_m
        for n in seg.segments:
            if n not in self._graph.label_ids:
                self._graph.label_ids[n] = self._graph.new_region_id()
        index = sorted(seg.segments)
        origin = np.asarray(self.vmap.origin, float)
        clo_world = origin + lo * res
        n_max = max(index) if index else 0
        counts, sums, box_lo, box_hi, seeds = label_stats(seg.labels, n_free, seg.clearance_m, n_max)
        for n in index:
            s = seg.segments[n]
            rid = self._graph.label_ids[n]
            bmin = clo_world + box_lo[n] * f * res
            bmax = clo_world + box_hi[n] * f * res
            centroid = clo_world + (sums[n] / counts[n] + 0.5) * f * res if counts[n] > 0 else (bmin + bmax) / 2
            seed = clo_world + (seeds[n] + 0.5) * f * res
            rtype = RegionType.ENTRY if s.touches_bounds else SHAPE_TYPE[s.shape]
            reg = self.regions.get(rid)
            if reg is None:
                reg = Region(rid, rtype, seed, centroid, bmin, bmax, 0.0, discovered_time_s=time_s)
                self.regions[rid] = reg
                result.added.append(rid)
            reg.type, reg.shape, reg.known, reg.touches_bounds = rtype, s.shape, True, s.touches_bounds
            reg.seed, reg.centroid, reg.bbox_min, reg.bbox_max = seed, centroid, bmin, bmax
            reg.volume_m3 = float(counts[n] * res**3)
            reg.entrance_ids = []
        rebuild_entrances(self._graph, seg, fine, lo, origin, self._entrance_widths)

    def _assign_clusters(self, clusters: list) -> None:
        self._clusters = {int(c.id): c for c in clusters}
        self._cluster_region = {}
        for c in clusters:
            vox = np.asarray(c.voxels, np.int64)
            pts = self.vmap.index_to_world(vox[:: max(1, len(vox) // 50)])
            labs = self._label_at(pts, search=1)
            labs = labs[labs > 0]
            rids = [self._graph.label_ids[int(np.bincount(labs).argmax())]] if len(labs) else []
            rids += [p.id for p in self._graph.placeholders.values() if int(c.id) in p.opening.cluster_ids]
            self._cluster_region[int(c.id)] = rids
        for r in self.regions.values():
            r.frontier_ids = sorted(c for c, rids in self._cluster_region.items() if r.id in rids)
