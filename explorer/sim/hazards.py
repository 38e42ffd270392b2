"""How hazards change what the drone's sensors perceive: obscurants (fog, dust, smoke, dirt) degrade the
time-of-flight camera, and a remote gas detector reads flammable gas along its beams.

Why a model at all: the paper's reasoner avoids regions whose vision or gas values are bad, and those
values must reach the drone through its sensors, never from the scene file. A real ToF camera in an
obscurant loses range (the light is absorbed and scattered), returns spurious near points (backscatter
from droplets / particles) and drops returns (too little light or multipath). Vision is what makes the
drone call a region foggy; a gas reading is what makes it call it flammable.

The model, per ray, against the obscurant boxes it reaches before it hits a wall:
- Range budget: in clear air the camera sees to `range_m`; inside an unbounded medium only to
  `MEDIA[value].penetration_m` (its visibility). Every metre of medium spends range_m / penetration_m
  metres of the budget (the two-way attenuation of the ToF range equation, linearised), so a ray that
  crosses 2 m of fog still sees a wall a few metres beyond it. A ray whose budget runs out ends there
  with `hit=False` (no return; the space up to there really is free of walls). Boxes on one ray add up.
- `MEDIA[value].backscatter_fraction`: a ray that crossed at least `penetration_m` of the medium
  returns a spurious hit with this probability (shallower rays proportionally less) at a uniformly
  random depth in `[0, min(BACKSCATTER_MAX_DEPTH_M, depth reached)]` past its entry point, never nearer
  than `BACKSCATTER_MIN_RANGE_M` to the sensor (the camera's blind zone).
- `MEDIA[value].drop_fraction`: likewise the probability that the ray comes back with nothing usable:
  it is left out of the scan.
The first medium a ray enters decides its backscatter / drop draw. A "clear" box changes nothing, and
no hazard occludes walls for rays that do not enter an obscurant.
The vision value is perceived from the rays that reached a box (the camera sees the medium's effect).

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

    t_end:    (n,) float32, where each ray now ends (a wall, max range, where the medium used up its
              range budget, or a spurious return).
    spurious: (n,) bool, rays replaced by a backscatter return at `t_end`.
    dropped:  (n,) bool, rays to leave out of the scan.
    met:      (n_boxes, n) bool, which kept ray reached which vision box before it ended.
    t_enter:  (n_boxes, n) float32 entry distances (t_surface where the ray does not reach the box).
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


def _budget_spent(p: np.ndarray, enter: np.ndarray, exit_: np.ndarray, extra: np.ndarray) -> np.ndarray:
    """Range budget (metres) spent by travelling to distance `p` (m, n): p plus `extra` (k,) metres per
    metre inside each box, whose clipped extents along each ray are `enter`, `exit_` (k, n)."""
    spent = p.copy()
    for b in range(len(extra)):
        spent += extra[b] * np.clip(p - enter[b], 0.0, exit_[b] - enter[b])
    return spent


def _budget_end(
    t_surface: np.ndarray, enter: np.ndarray, exit_: np.ndarray, extra: np.ndarray, range_m: float
) -> np.ndarray:
    """(n,) float32: where each ray's range budget runs out, or `t_surface` if it lasts. The spent
    budget is piecewise linear between the box boundaries: find the segment where it crosses range_m
    and interpolate."""
    budget = np.float32(range_m)
    t_end = t_surface.copy()
    total = _budget_spent(t_surface[None, :], enter, exit_, extra)[0]
    idx = np.flatnonzero(total > budget * (1 + 1e-6))
    if idx.size == 0:
        return t_end
    e, x = enter[:, idx], exit_[:, idx]
    breaks = np.concatenate([np.zeros((1, idx.size), np.float32), np.sort(np.concatenate([e, x]), axis=0),
                             t_surface[None, idx]])
    spent = np.stack([_budget_spent(row[None, :], e, x, extra)[0] for row in breaks])
    j = np.argmax(spent > budget, axis=0)  # >= 1: nothing is spent at 0
    cols = np.arange(idx.size)
    p0, p1 = breaks[j - 1, cols], breaks[j, cols]
    s0, s1 = spent[j - 1, cols], spent[j, cols]
    t_end[idx] = p0 + (budget - s0) * (p1 - p0) / np.maximum(s1 - s0, np.float32(1e-12))
    return t_end


def apply_vision(
    origin: np.ndarray,
    inv_dirs: np.ndarray,
    t_surface: np.ndarray,
    range_m: float,
    boxes: Sequence[Hazard],
    rng: np.random.Generator,
) -> VisionEffect:
    """Degrade rays that cross obscurant boxes. `t_surface` (n,) float32: distance to the wall hit, or
    `range_m` for rays that hit nothing. Only the part of a box before the wall takes effect."""
    n, k = t_surface.shape[0], len(boxes)
    enter = np.empty((k, n), dtype=np.float32)
    exit_ = np.empty((k, n), dtype=np.float32)
    media = [MEDIA[h.vision] for h in boxes]
    for b, hazard in enumerate(boxes):
        t_in, t_out = slab_intersect(origin, inv_dirs, hazard.box.min, hazard.box.max)
        reaches = (t_in < t_out) & (t_in < t_surface)
        enter[b] = np.where(reaches, t_in, t_surface)
        exit_[b] = np.where(reaches, np.minimum(t_out, t_surface), t_surface)
    extra = np.array([range_m / m.penetration_m - 1.0 for m in media], dtype=np.float32)
    t_end = _budget_end(t_surface, enter, exit_, extra, range_m)
    met = enter < t_end[None, :]
    any_met = met.any(axis=0)
    spurious = np.zeros(n, dtype=bool)
    dropped = np.zeros(n, dtype=bool)
    idx = np.flatnonzero(any_met)
    if idx.size:
        if k == 1:
            first = np.zeros(idx.size, dtype=np.intp)
        else:
            first = np.argmin(np.where(met[:, idx], enter[:, idx], np.inf), axis=0)
        entry = enter[first, idx]
        depth = np.minimum(exit_[first, idx], t_end[idx]) - entry
        pen = np.array([m.penetration_m for m in media], dtype=np.float32)[first]
        weight = np.minimum(depth / pen, np.float32(1.0))
        p_bs = np.array([m.backscatter_fraction for m in media], dtype=np.float32)[first] * weight
        p_drop = np.array([m.drop_fraction for m in media], dtype=np.float32)[first] * weight
        draw = rng.random(idx.size, dtype=np.float32)
        is_bs = draw < p_bs
        dropped[idx] = ~is_bs & (draw < p_bs + p_drop)
        bs = idx[is_bs]
        if bs.size:
            reach = np.minimum(depth[is_bs], np.float32(BACKSCATTER_MAX_DEPTH_M))
            t_fake = entry[is_bs] + rng.random(bs.size, dtype=np.float32) * reach
            t_end[bs] = np.minimum(np.maximum(t_fake, np.float32(BACKSCATTER_MIN_RANGE_M)), t_end[bs])
            spurious[bs] = True
            # a spurious return ends the ray: boxes behind it were never reached
            met[:, bs] &= enter[:, bs] < t_end[bs][None, :]
            met[first[is_bs], bs] = True
    met &= ~dropped[None, :]
    return VisionEffect(t_end=t_end, spurious=spurious, dropped=dropped, met=met, t_enter=enter)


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
