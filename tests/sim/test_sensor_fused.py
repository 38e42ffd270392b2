"""The compiled post-processing of `ToFSensor.scan` gives the same scans, bit for bit, as the numpy
expressions it replaced (kept here as the reference): noise, clipping, obscurant cuts, drops, endpoints,
with fog, dust and gas next to the sensor and in clear air, over many origins and seeds."""

from __future__ import annotations

import numpy as np
import pytest
from sim_fixtures import rough_tunnel

from explorer.common.scan import Scan
from explorer.scene.model import Box, Hazard, Scene
from explorer.sim import ToFSensor
from explorer.sim.hazards import apply_vision, gas_observations, vision_observations


def reference_scan(sensor: ToFSensor, origin: np.ndarray, time_s: float = 0.0) -> Scan:
    """The numpy implementation of `ToFSensor.scan` before the compiled kernels (same draws, same order)."""
    origin = np.asarray(origin, dtype=np.float64).reshape(3)
    rng = sensor.draws_for_next_scan()
    range_m = np.float32(sensor.spec.range_m)
    t_hit = sensor._cast(origin)
    hit = t_hit <= range_m
    t_surface = np.where(hit, t_hit, range_m)
    t = t_surface
    if sensor.spec.noise_std_m > 0:
        noise = rng.standard_normal(t.shape[0], dtype=np.float32) * np.float32(sensor.spec.noise_std_m)
        t = np.clip(t_surface + np.where(hit, noise, np.float32(0.0)), 0.0, range_m)
    boxes = sensor._near(sensor._vision_boxes, origin, sensor.spec.range_m)
    vision_obs: tuple = ()
    vision, keep = "clear", None
    if boxes:
        effect = apply_vision(origin, sensor._inv_dirs, t_surface, sensor.spec.range_m, boxes, rng)
        cut = effect.t_end < t_surface
        t = np.where(cut, effect.t_end, t)
        hit = (hit & ~cut) | effect.spurious
        keep = ~effect.dropped
        vision_obs, vision = vision_observations(origin, sensor._dirs64, boxes, effect)
    gas_obs: tuple = ()
    gas = "notFlammable"
    gas_boxes = sensor._near(sensor._gas_boxes, origin, sensor.gas_range_m)
    if gas_boxes:
        gas_obs, gas = gas_observations(origin, sensor._dirs64, sensor._inv_dirs, t_surface, gas_boxes,
                                        sensor.gas_range_m)
    endpoints = origin.astype(np.float32) + sensor.directions * t[:, None]
    if keep is not None:
        endpoints, hit = np.compress(keep, endpoints, axis=0), hit[keep]
    return Scan(origin=origin, endpoints=endpoints, hit=hit, time_s=float(time_s), vision=vision, gas=gas,
                observations=vision_obs + gas_obs)


def tunnel_with_hazards() -> Scene:
    """A rough 24 m x 3 m x 2.6 m tunnel along x with fog, dust (overlapping) and a gas box in it."""
    return rough_tunnel(name="hazard-tunnel", hazards=(
        Hazard("fog", Box(np.array([6.0, -1.5, 0.0]), np.array([10.0, 1.5, 2.6])), vision="fog"),
        Hazard("dust", Box(np.array([9.0, -1.5, 0.0]), np.array([13.0, 1.5, 2.6])), vision="dust"),
        Hazard("gas", Box(np.array([16.0, -1.5, 0.0]), np.array([19.0, 1.5, 2.6])), gas="flammable"),
    ))


def assert_same_scan(a: Scan, b: Scan) -> None:
    assert a.endpoints.dtype == b.endpoints.dtype == np.float32 and a.hit.dtype == b.hit.dtype == np.bool_
    assert a.endpoints.shape == b.endpoints.shape
    assert a.endpoints.tobytes() == b.endpoints.tobytes() and a.hit.tobytes() == b.hit.tobytes()
    assert (a.vision, a.gas, a.time_s) == (b.vision, b.gas, b.time_s)
    assert len(a.observations) == len(b.observations)
    for x, y in zip(a.observations, b.observations, strict=True):
        assert (x.kind, x.value, x.rays) == (y.kind, y.value, y.rays)
        assert np.array_equal(x.position, y.position) and np.array_equal(x.points, y.points)


@pytest.mark.parametrize("seed", [0, 7])
def test_scans_equal_the_numpy_reference_bit_for_bit(seed):
    scene = tunnel_with_hazards()
    fused, reference = ToFSensor(scene, seed=seed), ToFSensor(scene, seed=seed)
    rng = np.random.default_rng(seed)
    visions, dropped = set(), 0
    for x in np.linspace(0.5, 23.5, 24):
        origin = np.array([x, 0.0, 1.3]) + rng.normal(0.0, [0.05, 0.4, 0.3])
        a, b = fused.scan(origin, time_s=x), reference_scan(reference, origin, time_s=x)
        assert_same_scan(a, b)
        visions.add(a.vision)
        dropped += fused.n_rays - len(a.hit)
    assert {"clear", "fog", "dust"} <= visions or {"clear", "fog"} <= visions  # the hazard paths ran
    assert dropped > 0  # obscurants dropped rays: the compaction path ran


def test_noiseless_and_out_of_range_scans_equal_the_reference():
    scene = tunnel_with_hazards()
    from dataclasses import replace

    spec = replace(scene.sensor, noise_std_m=0.0, range_m=4.0)
    fused, reference = ToFSensor(scene, spec=spec), ToFSensor(scene, spec=spec)
    for origin in ([2.0, 0.0, 1.3], [8.0, 0.5, 1.0], [17.5, -0.5, 1.5]):
        a, b = fused.scan(np.array(origin)), reference_scan(reference, np.array(origin))
        assert_same_scan(a, b)
        assert not a.hit.all()  # some rays ran to max range
