"""The scan's random numbers from table windows: the right distribution, independent of the caller's
use, reproducible per seed and scan, different from scan to scan."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from explorer.scene.model import Scene, SensorSpec
from explorer.sim import ToFSensor
from explorer.sim.draws import TABLE_SIZE, WindowDraws


def test_windows_have_the_distribution_and_are_read_only() -> None:
    draws = WindowDraws(np.random.default_rng(3))
    normal = draws.standard_normal(32760, dtype=np.float32)
    uniform = draws.random(32760, dtype=np.float32)
    assert normal.dtype == np.float32 and uniform.dtype == np.float32
    assert abs(normal.mean()) < 0.03 and abs(normal.std() - 1.0) < 0.03
    assert uniform.min() >= 0.0 and uniform.max() < 1.0 and abs(uniform.mean() - 0.5) < 0.01
    assert not normal.flags.writeable and not uniform.flags.writeable
    # neighbouring numbers are independent: no lag-1 correlation
    assert abs(np.corrcoef(normal[:-1], normal[1:])[0, 1]) < 0.03


def test_scans_draw_reproducibly_and_differently() -> None:
    def noise_of(seed: int, scans: int) -> list[np.ndarray]:
        gen = [WindowDraws(np.random.default_rng((seed, k))) for k in range(scans)]
        return [g.standard_normal(1000).copy() for g in gen]

    a, b, c = noise_of(0, 5), noise_of(0, 5), noise_of(1, 5)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not any(np.array_equal(x, y) for x, y in zip(a, c, strict=True))
    assert len({x.tobytes() for x in a}) == 5


def test_windows_longer_than_a_quarter_table_come_from_a_longer_table() -> None:
    n = TABLE_SIZE // 2
    window = WindowDraws(np.random.default_rng(0)).standard_normal(n)
    assert window.shape == (n,)


def test_only_float32_is_served() -> None:
    with pytest.raises(TypeError, match="float32"):
        WindowDraws(np.random.default_rng(0)).random(10, dtype=np.float64)


def test_sensor_noise_is_the_specs_std_and_changes_per_scan() -> None:
    box = trimesh.creation.box(extents=[20.0, 20.0, 20.0])
    scene = Scene(name="box", description="", vertices=np.asarray(box.vertices), faces=np.asarray(box.faces),
                  start=np.zeros(3), bounds_min=np.full(3, -10.0), bounds_max=np.full(3, 10.0),
                  sensor=SensorSpec(range_m=30.0, noise_std_m=0.05))
    sensor = ToFSensor(scene, seed=4)
    truth = sensor.distances(np.zeros(3))
    first, second = (np.linalg.norm(sensor.scan(np.zeros(3)).endpoints, axis=1) for _ in range(2))
    err1, err2 = first - truth, second - truth
    assert abs(err1.std() - 0.05) < 0.005 and abs(err1.mean()) < 0.003
    assert abs(np.corrcoef(err1, err2)[0, 1]) < 0.05
