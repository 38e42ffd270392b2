"""The simulated 360 degree time-of-flight camera (the paper's Dragonfly) and its gas detector.

One `ToFSensor` per scene: the wall mesh goes into a ray caster once (Embree traced in coherent packets,
`explorer.sim.embree_cast`, or open3d's `RaycastingScene`), and the ray direction table is built once
from the `SensorSpec`, so a scan is one cast plus compiled post-processing (about 32,000 rays in a few
milliseconds). Hazard degradation lives in `explorer.sim.hazards`.

What the drone gets is a `Scan` (see `explorer.common.scan`): only what the rays really met. A hazard
behind a wall is never reported, and a hazard value is known only once a ray reached its box.
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
import open3d as o3d
from numba import njit

from explorer.common.scan import Scan
from explorer.log import get_logger
from explorer.scene.model import Scene, SensorSpec
from explorer.sim import embree_cast
from explorer.sim.draws import WindowDraws
from explorer.sim.embree_cast import PacketCaster, packet_order
from explorer.sim.hazards import (
    DEFAULT_GAS_RANGE_M,
    apply_vision,
    box_distance,
    gas_hazards,
    gas_observations,
    vision_hazards,
    vision_observations,
)

log = get_logger(__name__)

_MIN_DIR_COMPONENT = 1e-12
_NO_NOISE = np.zeros(0, np.float32)


@njit(cache=True, nogil=True)
def _ranges_kernel(t_hit, noise, std, range_m, hit, t_surface, t):  # pragma: no cover - compiled
    """Per ray, in float32 as the numpy expressions it replaces: hit = t_hit <= range_m; t_surface =
    t_hit where hit else range_m; t = clip(t_surface + noise * std where hit, 0, range_m) (t = t_surface
    when `noise` is empty). One pass instead of five temporaries of 32,000 rays."""
    n = t_hit.shape[0]
    use_noise = noise.shape[0] == n
    zero = np.float32(0.0)
    for i in range(n):
        th = t_hit[i]
        h = th <= range_m
        ts = th if h else range_m
        hit[i] = h
        t_surface[i] = ts
        if use_noise:
            v = ts + (noise[i] * std if h else zero)
            if v < zero:
                v = zero
            elif v > range_m:
                v = range_m
            t[i] = v
        else:
            t[i] = ts


@njit(cache=True, nogil=True)
def _endpoints_kernel(origin, dirs, t, hit, t_end, t_surface, spurious, dropped, vision):  # pragma: no cover
    """(m, 3) float32 endpoints origin + dirs * t' and (m,) hit' of the kept rays, in ray order, where
    (with `vision`) t' = t_end where t_end < t_surface else t, hit' = (hit and not cut) or spurious and
    the kept rays are the not dropped ones; without `vision` t' = t, hit' = hit, all rays kept."""
    n = t.shape[0]
    m = n
    if vision:
        for i in range(n):
            if dropped[i]:
                m -= 1
    out = np.empty((m, 3), np.float32)
    out_hit = np.empty(m, np.bool_)
    ox, oy, oz = origin[0], origin[1], origin[2]
    j = 0
    for i in range(n):
        ti = t[i]
        hi = hit[i]
        if vision:
            if dropped[i]:
                continue
            if t_end[i] < t_surface[i]:
                ti = t_end[i]
                hi = False
            hi = hi or spurious[i]
        out[j, 0] = ox + dirs[i, 0] * ti
        out[j, 1] = oy + dirs[i, 1] * ti
        out[j, 2] = oz + dirs[i, 2] * ti
        out_hit[j] = hi
        j += 1
    return out, out_hit


@njit(cache=True, nogil=True)
def _set_origins(rays, origin):  # pragma: no cover - compiled
    """rays[:, :3] = origin for the (n, 6) float32 ray buffer: numpy's broadcast into three of six
    columns walks the buffer element by element (about 0.2 ms a scan, as much as the noise draw)."""
    ox, oy, oz = origin[0], origin[1], origin[2]
    for i in range(rays.shape[0]):
        rays[i, 0] = ox
        rays[i, 1] = oy
        rays[i, 2] = oz


def _grid_angles(spec: SensorSpec) -> tuple[np.ndarray, np.ndarray]:
    """(azimuths, elevations) in degrees of the sensor's direction grid (see `ray_directions`)."""
    if spec.h_res_deg <= 0 or spec.v_res_deg <= 0 or spec.h_fov_deg <= 0 or spec.v_fov_deg < 0:
        raise ValueError(f"sensor field of view and resolution must be positive, got {spec}")
    if spec.h_fov_deg >= 360.0:
        n_h = max(1, int(round(360.0 / spec.h_res_deg)))
        azimuth = np.arange(n_h) * (360.0 / n_h)
    else:
        n_h = max(1, int(round(spec.h_fov_deg / spec.h_res_deg)))
        azimuth = np.linspace(-spec.h_fov_deg / 2, spec.h_fov_deg / 2, n_h + 1)
    half_v = min(spec.v_fov_deg, 180.0) / 2
    n_v = int(round(2 * half_v / spec.v_res_deg))
    elevation = np.linspace(-half_v, half_v, n_v + 1) if n_v > 0 else np.zeros(1)
    return azimuth, elevation


def direction_grid_shape(spec: SensorSpec) -> tuple[int, int]:
    """(elevations, azimuths): the shape of the row-major grid `ray_directions` returns."""
    azimuth, elevation = _grid_angles(spec)
    return len(elevation), len(azimuth)


def ray_directions(spec: SensorSpec) -> np.ndarray:
    """(n, 3) float32 unit vectors, sensor frame = world frame axes (the drone does not rotate its
    camera): azimuths every `h_res_deg` over `h_fov_deg` (a full circle without a duplicate at 360,
    else centred on +x, both ends included), elevations every `v_res_deg` over `v_fov_deg` centred on
    the horizontal, both ends included (so the horizontal ray is always there).
    Default spec: 360 x 91 = 32,760 rays. Row-major: elevation outer, azimuth inner."""
    azimuth, elevation = _grid_angles(spec)
    az, el = np.meshgrid(np.radians(azimuth), np.radians(elevation))
    dirs = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1).reshape(-1, 3)
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    return dirs.astype(np.float32)


class ToFSensor:
    """Ray-cast ToF camera over a scene's wall mesh, with range noise, obscurant degradation and a
    remote gas detector.

    scene:       the walls (`vertices`, `faces`) and `hazards`; `scene.sensor` is the default spec.
    spec:        field of view, resolution, range and noise; None = `scene.sensor`.
    seed:        noise seed; scan k of a sensor draws from `default_rng((seed, k))` (through
                 `WindowDraws`), so the same seed and the same sequence of scans give the same scans.
    gas_range_m: how far (metres) the gas detector's beams read.
    ray_caster:  "auto" (Embree's coherent packets when the library loads, else open3d), "embree" or
                 "open3d". Both give the same distances (to 1e-5 m); the packets take half the time on
                 one core instead of two.

    Not thread-safe: scans share one ray buffer.
    """

    def __init__(
        self,
        scene: Scene,
        spec: SensorSpec | None = None,
        seed: int = 0,
        gas_range_m: float = DEFAULT_GAS_RANGE_M,
        ray_caster: str = "auto",
    ) -> None:
        self.spec = spec if spec is not None else scene.sensor
        if self.spec.range_m <= 0 or self.spec.noise_std_m < 0:
            raise ValueError(f"sensor range must be > 0 and noise >= 0, got {self.spec}")
        if gas_range_m < 0:
            raise ValueError(f"gas_range_m must be >= 0, got {gas_range_m}")
        if ray_caster not in ("auto", "embree", "open3d"):
            raise ValueError(f"ray_caster must be auto, embree or open3d, got {ray_caster!r}")
        if ray_caster == "embree" and not embree_cast.available():
            raise RuntimeError("ray_caster='embree' but the Embree library of embreex cannot be loaded")
        self.seed = int(seed)
        self.gas_range_m = float(gas_range_m)
        self.scans_taken = 0
        vertices = np.ascontiguousarray(scene.vertices, dtype=np.float32)
        faces = np.ascontiguousarray(scene.faces, dtype=np.uint32)
        self.directions = ray_directions(self.spec)
        self._packets: PacketCaster | None = None
        self._ahead_pool: ThreadPoolExecutor | None = None
        self._ahead: tuple[np.ndarray, Future] | None = None
        self._raycaster: o3d.t.geometry.RaycastingScene | None = None
        if ray_caster != "open3d" and embree_cast.available():
            rows, columns = direction_grid_shape(self.spec)
            # lane 0: the scan's own cast; lane 1: the next scan's, cast ahead in a thread (`scan`)
            self._packets = PacketCaster(vertices, faces, self.directions, packet_order(rows, columns), lanes=2)
            self._packets.cast(np.zeros(3))  # load the compiled loop now, not in a scan or a thread
            self._ahead_pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="scan-ahead")
        else:
            self._raycaster = o3d.t.geometry.RaycastingScene()
            if len(faces):
                self._raycaster.add_triangles(o3d.core.Tensor.from_numpy(vertices), o3d.core.Tensor.from_numpy(faces))
            # open3d builds its BVH on the first query: pay for it here, not in the first scan
            self._raycaster.cast_rays(o3d.core.Tensor.from_numpy(np.array([[0, 0, 0, 0, 0, 1]], dtype=np.float32)))
            self._rays = np.zeros((len(self.directions), 6), dtype=np.float32)
            self._rays[:, 3:] = self.directions
            self._rays_tensor = o3d.core.Tensor.from_numpy(self._rays)  # shares memory with self._rays
        self._vision_boxes = vision_hazards(scene.hazards)
        self._gas_boxes = gas_hazards(scene.hazards)
        d = self.directions
        self._dirs64 = d.astype(np.float64)
        safe = np.where(np.abs(d) < _MIN_DIR_COMPONENT, np.copysign(_MIN_DIR_COMPONENT, d), d)
        self._inv_dirs = np.ascontiguousarray((1.0 / safe).T, dtype=np.float32)  # (3, n)
        if self._vision_boxes:  # load the compiled obscurant pass now, not in the first scan
            one_ray = np.ascontiguousarray(self._inv_dirs[:, :1])
            apply_vision(np.zeros(3), one_ray, np.ones(1, np.float32), self.spec.range_m,
                         self._vision_boxes[:1], WindowDraws(np.random.default_rng(0)))
        log.debug("ToF sensor: %d rays, range %.1f m, %d triangles", len(d), self.spec.range_m, len(faces))

    @property
    def n_rays(self) -> int:
        """Rays cast per scan (before dropped rays are removed)."""
        return int(self.directions.shape[0])

    @property
    def period_s(self) -> float:
        """Seconds between two frames at the spec's rate."""
        return 1.0 / self.spec.rate_hz if self.spec.rate_hz > 0 else 0.0

    def distances(self, origin: np.ndarray) -> np.ndarray:
        """(n,) float32: noiseless distance to the first wall along every ray, inf where none.
        Geometry only, no hazards: for tests and tools, not for the drone's decisions."""
        return self._cast(np.asarray(origin, dtype=np.float64)).copy()

    def _cast(self, origin: np.ndarray) -> np.ndarray:
        """(n,) float32 wall distances from `origin` (inf = none), valid until the next cast: Embree's
        coherent packets (`explorer.sim.embree_cast`), or one open3d `cast_rays` over the shared buffer."""
        if self._packets is not None:
            return self._packets.cast(origin)
        assert self._raycaster is not None
        _set_origins(self._rays, origin.astype(np.float32))
        return self._raycaster.cast_rays(self._rays_tensor)["t_hit"].numpy()

    def _cast_for_scan(self, origin: np.ndarray, next_origin: np.ndarray | None) -> np.ndarray:
        """`_cast(origin)`, taken from the cast started ahead when it was for this very origin (a flight
        that went on as planned); then the cast of `next_origin` starts in the background, where it
        runs on the other core while this scan is fused into the map (the compiled loop releases the
        GIL). The distances depend on the origin alone, so a scan is the same either way."""
        t_hit = None
        if self._ahead is not None:
            ahead_origin, pending = self._ahead
            self._ahead = None
            distances = pending.result()  # always waited for: lane 1 is free again after this
            if np.array_equal(ahead_origin, origin):
                assert self._packets is not None
                t_hit = self._packets.lane_output(0)
                np.copyto(t_hit, distances)
        if t_hit is None:
            t_hit = self._cast(origin)
        packets = self._packets
        if next_origin is not None and self._ahead_pool is not None and packets is not None:
            ahead = np.array(next_origin, dtype=np.float64).reshape(3)
            self._ahead = (ahead, self._ahead_pool.submit(packets.cast, ahead, 1))
        return t_hit

    def close(self) -> None:
        """Stop the look-ahead thread (it also ends when the sensor is garbage-collected)."""
        if self._ahead is not None:
            self._ahead[1].result()
            self._ahead = None
        if self._ahead_pool is not None:
            self._ahead_pool.shutdown(wait=True)
            self._ahead_pool = None

    def draws_for_next_scan(self) -> WindowDraws:
        """The random numbers of the next scan (counts it taken): noise, then the obscurants' draws."""
        draws = WindowDraws(np.random.default_rng((self.seed, self.scans_taken)))
        self.scans_taken += 1
        return draws

    def scan(self, origin: np.ndarray, time_s: float = 0.0, next_origin: np.ndarray | None = None) -> Scan:
        """One snapshot from `origin` (3,) metres, world frame, at simulated time `time_s`.
        next_origin: where the next scan is expected to be taken (the next configuration of a flight):
        its ray cast starts in the background now; a scan elsewhere simply casts anew."""
        origin = np.asarray(origin, dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(origin)):
            raise ValueError(f"scan origin must be finite, got {origin}")
        if next_origin is not None and not np.all(np.isfinite(next_origin)):
            raise ValueError(f"next scan origin must be finite, got {next_origin}")
        rng = self.draws_for_next_scan()
        range_m = np.float32(self.spec.range_m)
        t_hit = self._cast_for_scan(origin, next_origin)
        n = t_hit.shape[0]
        noise: np.ndarray = _NO_NOISE
        if self.spec.noise_std_m > 0:  # drawn first, as before the hazards' draws: same stream
            noise = rng.standard_normal(n, dtype=np.float32)
        hit, t_surface, t = np.empty(n, np.bool_), np.empty(n, np.float32), np.empty(n, np.float32)
        _ranges_kernel(t_hit, noise, np.float32(self.spec.noise_std_m), range_m, hit, t_surface, t)

        vision_boxes = self._near(self._vision_boxes, origin, self.spec.range_m)
        vision_obs: tuple = ()
        vision = "clear"
        effect = None
        if vision_boxes:
            effect = apply_vision(origin, self._inv_dirs, t_surface, self.spec.range_m, vision_boxes, rng)
            vision_obs, vision = vision_observations(origin, self._dirs64, vision_boxes, effect)

        gas_obs: tuple = ()
        gas = "notFlammable"
        gas_boxes = self._near(self._gas_boxes, origin, self.gas_range_m)
        if gas_boxes:
            gas_obs, gas = gas_observations(
                origin, self._dirs64, self._inv_dirs, t_surface, gas_boxes, self.gas_range_m
            )

        if effect is None:
            endpoints, hit = _endpoints_kernel(origin.astype(np.float32), self.directions, t, hit, t, t,
                                               hit, hit, False)
        else:
            endpoints, hit = _endpoints_kernel(origin.astype(np.float32), self.directions, t, hit, effect.t_end,
                                               t_surface, effect.spurious, effect.dropped, True)
        return Scan(
            origin=origin,
            endpoints=endpoints,
            hit=hit,
            time_s=float(time_s),
            vision=vision,
            gas=gas,
            observations=vision_obs + gas_obs,
        )

    @staticmethod
    def _near(hazards: tuple, origin: np.ndarray, reach_m: float) -> tuple:
        """The hazards whose box is closer than `reach_m` to `origin`: the others cannot be met."""
        return tuple(h for h in hazards if box_distance(origin, h.box.min, h.box.max) < reach_m)
