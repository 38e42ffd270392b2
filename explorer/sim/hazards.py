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
from numba import njit

from explorer.common.scan import HazardObservation
from explorer.scene.model import Hazard
from explorer.sim.draws import WindowDraws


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


@njit(cache=True, nogil=True)
def _vision_kernel(  # noqa: C901 - one fused pass per ray keeps a scan in the millisecond range
    inv_dirs, t_surface, range_m, box_lo, box_hi, penetration, backscatter, drop, u_event, u_depth,
    t_end, spurious, dropped, met, enter,
):
    """Per ray i (inv_dirs (3, n) float32: inverse directions, finite) against the k obscurant boxes
    (box_lo/box_hi (k, 3) float32, relative to the sensor; penetration/backscatter/drop (k,) float32):
    slab entry/exit clipped to t_surface[i], the range budget end, then the backscatter / drop event
    from uniform draws u_event/u_depth (n,) float32.
    Writes t_end (n,), spurious (n,), dropped (n,), met (k, n), enter (k, n)."""
    n = inv_dirs.shape[1]
    k = box_lo.shape[0]
    exit_ = np.empty(k, dtype=np.float32)
    extra = range_m / penetration - np.float32(1.0)  # budget metres per metre of medium, beyond 1
    zero, inf = np.float32(0.0), np.float32(np.inf)
    for i in range(n):
        ts = t_surface[i]
        for b in range(k):
            t_in, t_out = zero, inf
            for a in range(3):
                t1, t2 = box_lo[b, a] * inv_dirs[a, i], box_hi[b, a] * inv_dirs[a, i]
                t_in = max(t_in, min(t1, t2))
                t_out = min(t_out, max(t1, t2))
            if t_in < t_out and t_in < ts:
                enter[b, i], exit_[b] = t_in, min(t_out, ts)
            else:
                enter[b, i], exit_[b] = ts, ts
        # range budget: spent(t) = t + sum_b extra_b * clip(t - enter_b, 0, exit_b - enter_b), monotone
        # and piecewise linear; bracket range_m between two box boundaries and interpolate
        end = ts
        spent_end = ts
        for b in range(k):
            spent_end += extra[b] * (exit_[b] - enter[b, i])
        if spent_end > range_m * (1.0 + 1e-6):
            p_lo, s_lo, p_hi, s_hi = np.float32(0.0), np.float32(0.0), ts, spent_end
            for c in range(2 * k):
                p = enter[c // 2, i] if c % 2 == 0 else exit_[c // 2]
                spent = p
                for b in range(k):
                    spent += extra[b] * min(max(p - enter[b, i], 0.0), exit_[b] - enter[b, i])
                if spent <= range_m and p > p_lo:
                    p_lo, s_lo = p, spent
                elif spent > range_m and p < p_hi:
                    p_hi, s_hi = p, spent
            end = p_lo + (range_m - s_lo) * (p_hi - p_lo) / max(s_hi - s_lo, 1e-12)
        first = -1
        for b in range(k):
            met[b, i] = enter[b, i] < end
            if met[b, i] and (first < 0 or enter[b, i] < enter[first, i]):
                first = b
        spurious[i] = False
        dropped[i] = False
        if first >= 0:
            depth = min(exit_[first], end) - enter[first, i]
            weight = min(depth / penetration[first], 1.0)
            p_bs = backscatter[first] * weight
            if u_event[i] < p_bs:
                spurious[i] = True
                fake = enter[first, i] + u_depth[i] * min(depth, BACKSCATTER_MAX_DEPTH_M)
                end = min(max(fake, BACKSCATTER_MIN_RANGE_M), end)
                for b in range(k):
                    met[b, i] = enter[b, i] < end
                met[first, i] = True
            elif u_event[i] < p_bs + drop[first] * weight:
                dropped[i] = True
                for b in range(k):
                    met[b, i] = False
        t_end[i] = end


def apply_vision(
    origin: np.ndarray,
    inv_dirs: np.ndarray,
    t_surface: np.ndarray,
    range_m: float,
    boxes: Sequence[Hazard],
    rng: np.random.Generator | WindowDraws,
) -> VisionEffect:
    """Degrade rays that cross obscurant boxes. `inv_dirs` (3, n) float32: the rays' inverse directions
    (finite: near-zero components clamped), axis-major, as for `slab_intersect`; `t_surface` (n,)
    float32: distance to the wall hit, or `range_m` for rays that hit nothing. Only the part of a box
    before the wall takes effect. One compiled pass over the rays (see `_vision_kernel`)."""
    n, k = t_surface.shape[0], len(boxes)
    media = [MEDIA[str(h.vision)] for h in boxes]
    effect = VisionEffect(
        t_end=np.empty(n, dtype=np.float32),
        spurious=np.empty(n, dtype=bool),
        dropped=np.empty(n, dtype=bool),
        met=np.empty((k, n), dtype=bool),
        t_enter=np.empty((k, n), dtype=np.float32),
    )
    origin = np.asarray(origin, dtype=np.float64)
    _vision_kernel(
        inv_dirs,
        t_surface.astype(np.float32, copy=False),
        np.float32(range_m),
        np.array([h.box.min - origin for h in boxes], dtype=np.float32),
        np.array([h.box.max - origin for h in boxes], dtype=np.float32),
        np.array([m.penetration_m for m in media], dtype=np.float32),
        np.array([m.backscatter_fraction for m in media], dtype=np.float32),
        np.array([m.drop_fraction for m in media], dtype=np.float32),
        rng.random(n, dtype=np.float32),
        rng.random(n, dtype=np.float32),
        effect.t_end,
        effect.spurious,
        effect.dropped,
        effect.met,
        effect.t_enter,
    )
    return effect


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
        value = str(hazard.vision)
        obs = _observation("vision", value, origin, dirs64, effect.t_enter[k], effect.met[k])
        if obs is not None:
            observations.append(obs)
            rays_by_value[value] = rays_by_value.get(value, 0) + obs.rays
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
        obs = _observation("gas", str(hazard.gas), origin, dirs64, t_enter, (t_enter < t_exit) & (t_enter < reach))
        if obs is not None:
            observations.append(obs)
    gas = "flammable" if any(o.value == "flammable" for o in observations) else "notFlammable"
    return tuple(observations), gas
