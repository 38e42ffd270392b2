"""How hazards change what the drone's sensors perceive: obscurants (fog, dust, smoke, dirt) degrade the
time-of-flight camera, and a remote gas detector reads flammable gas along its beams.

Why a model at all: the paper's reasoner avoids regions whose vision or gas values are bad, and those
values must reach the drone through its sensors, never from the scene file. A real ToF camera in an
obscurant loses range (the light is absorbed and scattered), returns spurious near points (backscatter
from droplets / particles) and drops returns (too little light or multipath). Vision is what makes the
drone call a region foggy; a gas reading is what makes it call it flammable.

The model, per ray, against the hazard boxes it meets before it reaches a wall:
- `MEDIA[value].penetration_m`: a ray that travels more than this inside the medium is extinguished
  there (it ends with `hit=False`, which only clears space the ray really crossed).
- `MEDIA[value].backscatter_fraction`: that fraction of the rays meeting the medium return a spurious
  hit at a uniformly random depth in `[0, min(BACKSCATTER_MAX_DEPTH_M, depth reached)]` past the entry
  point (never nearer than `BACKSCATTER_MIN_RANGE_M` to the sensor, the camera's blind zone).
- `MEDIA[value].drop_fraction`: that fraction comes back with nothing usable and is not reported.
The first medium a ray enters decides its backscatter / drop draw; every medium it crosses can cut it.
Boxes are not combined into one optical depth (overlapping media are rare in a scene file).
Hazards never occlude walls for rays that pass through clear air, and a "clear" box changes nothing.

Gas: a laser methane detector style sensor reads along the same beam directions out to
`DEFAULT_GAS_RANGE_M`; a beam that enters a gas box within that distance, before a wall, reads its gas.
Obscurants do not stop the gas beam here (open-path detectors work through moderate fog).

All arrays: `t` values are distances along unit rays in metres; (n,) float32/float64 per ray.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from explorer.scene.model import Hazard
from explorer.sim.scan import HazardObservation


@dataclass(frozen=True)
class Medium:
    """How one obscurant degrades the ToF camera (see the module docstring)."""

    penetration_m: float
    backscatter_fraction: float
    drop_fraction: float


MEDIA: dict[str, Medium] = {
    "fog": Medium(penetration_m=3.0, backscatter_fraction=0.08, drop_fraction=0.15),
    "dust": Medium(penetration_m=2.5, backscatter_fraction=0.10, drop_fraction=0.20),
    "smoke": Medium(penetration_m=2.0, backscatter_fraction=0.12, drop_fraction=0.25),
    "dirt": Medium(penetration_m=4.0, backscatter_fraction=0.05, drop_fraction=0.10),
}
BACKSCATTER_MAX_DEPTH_M = 1.5
BACKSCATTER_MIN_RANGE_M = 0.2
DEFAULT_GAS_RANGE_M = 4.0
MAX_OBSERVATION_POINTS = 1024
"""An observation keeps at most this many ray entry points (an even stride over the rays that met)."""


def slab_intersect(
    origin: np.ndarray, inv_dirs: np.ndarray, box_min: np.ndarray, box_max: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Entry and exit distances of rays from `origin` (3,) through an axis-aligned box.

    inv_dirs: (3, n) float32, the inverse ray directions stored axis-major (one contiguous row per
    axis: numpy reduces over a length-3 inner axis slowly). Returns (t_enter, t_exit), each (n,)
    float32, t_enter clipped at 0 (an origin inside the box enters at 0). A ray meets the box where
    t_enter < t_exit."""
    lo = (np.asarray(box_min, dtype=np.float64) - origin).astype(np.float32)
    hi = (np.asarray(box_max, dtype=np.float64) - origin).astype(np.float32)
    t_enter = np.zeros(inv_dirs.shape[1], dtype=np.float32)
    t_exit = np.full(inv_dirs.shape[1], np.inf, dtype=np.float32)
    for axis in range(3):
        t1 = inv_dirs[axis] * lo[axis]
        t2 = inv_dirs[axis] * hi[axis]
        np.maximum(t_enter, np.minimum(t1, t2), out=t_enter)
        np.minimum(t_exit, np.maximum(t1, t2), out=t_exit)
    return t_enter, t_exit


def box_distance(point: np.ndarray, box_min: np.ndarray, box_max: np.ndarray) -> float:
    """Euclidean distance (metres) from a point (3,) to a box; 0 inside."""
    return float(np.linalg.norm(np.maximum(0.0, np.maximum(box_min - point, point - box_max))))


@dataclass
class VisionEffect:
    """What the obscurants did to one scan's rays.

    t_end:    (n,) float32, where each ray now ends (a wall, max range or where a medium ate it).
    spurious: (n,) bool, rays replaced by a backscatter return at `t_end`.
    dropped:  (n,) bool, rays to leave out of the scan.
    met:      (n_boxes, n) bool, which kept ray reached which vision box before it ended.
    t_enter:  (n_boxes, n) float32 entry distances.
    """

    t_end: np.ndarray
    spurious: np.ndarray
    dropped: np.ndarray
    met: np.ndarray
    t_enter: np.ndarray


def vision_hazards(hazards: Sequence[Hazard]) -> tuple[Hazard, ...]:
    """The hazards that degrade the camera (a known non-clear vision value)."""
    return tuple(h for h in hazards if h.vision in MEDIA)


def gas_hazards(hazards: Sequence[Hazard]) -> tuple[Hazard, ...]:
    """The hazards a gas detector reads (any gas value)."""
    return tuple(h for h in hazards if h.gas is not None)


def apply_vision(
    origin: np.ndarray,
    inv_dirs: np.ndarray,
    t_surface: np.ndarray,
    boxes: Sequence[Hazard],
    rng: np.random.Generator,
) -> VisionEffect:
    """Degrade rays that cross obscurant boxes. `t_surface` (n,) float32: distance to the wall hit, or
    max range for rays that hit nothing. Only boxes reached before the wall take effect."""
    n = t_surface.shape[0]
    t_end = t_surface.copy()
    t_enter_all = np.full((len(boxes), n), np.inf, dtype=np.float32)
    cut_depth = np.zeros((len(boxes), n), dtype=np.float32)
    for k, hazard in enumerate(boxes):
        t_enter, t_exit = slab_intersect(origin, inv_dirs, hazard.box.min, hazard.box.max)
        reaches = (t_enter < t_exit) & (t_enter < t_surface)
        t_enter_all[k] = np.where(reaches, t_enter, np.inf)
        depth = np.minimum(t_exit, t_surface) - t_enter
        pen = np.float32(MEDIA[hazard.vision].penetration_m)
        eaten = reaches & (depth > pen)
        np.minimum(t_end, np.where(eaten, t_enter + pen, np.inf), out=t_end)
        cut_depth[k] = np.where(reaches, np.minimum(depth, pen), 0.0)
    met = t_enter_all < t_end[None, :]
    any_met = met.any(axis=0)
    spurious = np.zeros(n, dtype=bool)
    dropped = np.zeros(n, dtype=bool)
    if any_met.any():
        if len(boxes) == 1:
            first = np.zeros(n, dtype=np.intp)
        else:
            first = np.argmin(np.where(met, t_enter_all, np.inf), axis=0)
        backscatter = np.array([MEDIA[h.vision].backscatter_fraction for h in boxes], dtype=np.float32)
        drop = np.array([MEDIA[h.vision].drop_fraction for h in boxes], dtype=np.float32)
        draw = rng.random(n, dtype=np.float32)
        p_bs = backscatter[first]
        spurious = any_met & (draw < p_bs)
        dropped = any_met & ~spurious & (draw < p_bs + drop[first])
        idx = np.flatnonzero(spurious)
        if idx.size:
            entry = t_enter_all[first[idx], idx]
            reach = np.minimum(cut_depth[first[idx], idx], np.float32(BACKSCATTER_MAX_DEPTH_M))
            t_fake = entry + rng.random(idx.size, dtype=np.float32) * reach
            t_fake = np.maximum(t_fake, np.float32(BACKSCATTER_MIN_RANGE_M))
            t_end[idx] = np.minimum(t_fake, t_end[idx])
            # a spurious return ends the ray: later boxes on it were never reached
            met[:, idx] &= t_enter_all[:, idx] < t_end[idx][None, :]
            met[first[idx], idx] = True
    met &= ~dropped[None, :]
    return VisionEffect(t_end=t_end, spurious=spurious, dropped=dropped, met=met, t_enter=t_enter_all)


def _observation(
    kind: str, value: str, origin: np.ndarray, dirs64: np.ndarray, t_enter: np.ndarray, mask: np.ndarray
) -> HazardObservation | None:
    """The observation of one box from the rays in `mask` (n,) bool entering it at `t_enter` (n,);
    None when no ray met it. The mean entry point comes from one dot product (no (k, 3) temporary)."""
    rays = int(np.count_nonzero(mask))
    if rays == 0:
        return None
    t = np.where(mask, t_enter, np.float32(0.0)).astype(np.float64)
    position = origin + (t @ dirs64) / rays
    idx = np.flatnonzero(mask)
    idx = idx[:: max(1, -(-rays // MAX_OBSERVATION_POINTS))]
    points = (origin + dirs64[idx] * t[idx, None]).astype(np.float32)
    return HazardObservation(kind=kind, value=value, position=position, rays=rays, points=points)


def vision_observations(
    origin: np.ndarray, dirs64: np.ndarray, boxes: Sequence[Hazard], effect: VisionEffect
) -> tuple[tuple[HazardObservation, ...], str]:
    """One observation per box some kept ray reached, at the mean entry point, and the scan's vision
    value: the non-clear value met by the most rays, "clear" when none. `dirs64`: (n, 3) float64."""
    observations = []
    rays_by_value: dict[str, int] = {}
    for k, hazard in enumerate(boxes):
        obs = _observation("vision", hazard.vision, origin, dirs64, effect.t_enter[k], effect.met[k])
        if obs is not None:
            observations.append(obs)
            rays_by_value[hazard.vision] = rays_by_value.get(hazard.vision, 0) + obs.rays
    vision = max(rays_by_value, key=rays_by_value.__getitem__) if rays_by_value else "clear"
    return tuple(observations), vision


def gas_observations(
    origin: np.ndarray,
    dirs64: np.ndarray,
    inv_dirs: np.ndarray,
    t_wall: np.ndarray,
    boxes: Sequence[Hazard],
    gas_range_m: float,
) -> tuple[tuple[HazardObservation, ...], str]:
    """Gas readings: one observation per gas box a beam enters within `gas_range_m` and before the wall
    `t_wall` (n,) float32; the scan's gas value is "flammable" if any flammable box was read."""
    observations = []
    reach = np.minimum(t_wall, np.float32(gas_range_m))
    for hazard in boxes:
        if box_distance(origin, hazard.box.min, hazard.box.max) >= gas_range_m:
            continue
        t_enter, t_exit = slab_intersect(origin, inv_dirs, hazard.box.min, hazard.box.max)
        obs = _observation("gas", hazard.gas, origin, dirs64, t_enter, (t_enter < t_exit) & (t_enter < reach))
        if obs is not None:
            observations.append(obs)
    gas = "flammable" if any(o.value == "flammable" for o in observations) else "notFlammable"
    return tuple(observations), gas
