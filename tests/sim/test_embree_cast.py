"""The packet ray cast (explorer/sim/embree_cast.py) sees the same walls as open3d's RaycastingScene:
the same rays hit, at the same distances to float precision, on a rough tunnel and on the `mine`; and
a sensor gives the same scans with either caster."""

from __future__ import annotations

import os

import numpy as np
import pytest
from sim_fixtures import rough_tunnel

from explorer.scene import load_scene
from explorer.sim import ToFSensor, embree_cast
from explorer.sim.embree_cast import PacketCaster, packet_order
from explorer.sim.sensor import direction_grid_shape, ray_directions

pytestmark = pytest.mark.skipif(not embree_cast.available(), reason="embreex's Embree library not loadable")


def assert_same_distances(a: np.ndarray, b: np.ndarray) -> None:
    np.testing.assert_array_equal(np.isfinite(a), np.isfinite(b))  # the same rays hit
    both = np.isfinite(a)
    assert float(np.max(np.abs(a[both] - b[both]))) < 1e-4


def test_packet_order_is_a_permutation_of_neighbouring_tiles():
    order = packet_order(91, 360)
    assert sorted(order.tolist()) == list(range(91 * 360))
    rows, cols = np.divmod(order[:16], 360)  # the first packet: a 4 x 4 patch of the grid
    assert set(rows.tolist()) == {0, 1, 2, 3} and set(cols.tolist()) == {0, 1, 2, 3}
    rows, cols = np.divmod(order[-3:], 360)  # the last tile row holds only row 90 (91 = 22 * 4 + 3)
    assert set(rows.tolist()) == {90}


def test_agrees_with_open3d_on_a_rough_tunnel():
    scene = rough_tunnel()
    fast, reference = ToFSensor(scene, ray_caster="embree"), ToFSensor(scene, ray_caster="open3d")
    rng = np.random.default_rng(3)
    for origin in rng.uniform([0.5, -1.2, 0.4], [23.5, 1.2, 2.2], size=(20, 3)):
        assert_same_distances(fast.distances(origin), reference.distances(origin))


def test_agrees_with_open3d_in_the_mine():
    scene = load_scene("mine")
    fast, reference = ToFSensor(scene, ray_caster="embree"), ToFSensor(scene, ray_caster="open3d")
    start = np.asarray(scene.start, dtype=np.float64)
    for step in np.linspace(0.0, 12.0, 7):  # along the portal tunnel, eastwards from the start
        origin = start + np.array([step, 0.0, 0.0])
        assert_same_distances(fast.distances(origin), reference.distances(origin))


def test_scans_are_the_same_with_either_caster():
    scene = rough_tunnel()
    fast, reference = ToFSensor(scene, seed=5, ray_caster="embree"), ToFSensor(scene, seed=5, ray_caster="open3d")
    for origin in ([2.0, 0.0, 1.3], [11.0, 0.5, 1.0], [20.0, -0.8, 1.8]):
        a, b = fast.scan(np.array(origin)), reference.scan(np.array(origin))
        np.testing.assert_array_equal(a.hit, b.hit)
        np.testing.assert_allclose(a.endpoints, b.endpoints, atol=1e-4)


def test_directions_in_any_order_and_an_empty_mesh():
    scene = rough_tunnel()
    d = ray_directions(scene.sensor)
    order = packet_order(*direction_grid_shape(scene.sensor))
    tiled = PacketCaster(scene.vertices, scene.faces, d, order).cast(scene.start).copy()
    as_given = PacketCaster(scene.vertices, scene.faces, d).cast(scene.start)
    np.testing.assert_allclose(tiled, as_given, atol=1e-5)
    empty = PacketCaster(np.zeros((0, 3)), np.zeros((0, 3), np.uint32), d[:37]).cast(np.zeros(3))
    assert empty.shape == (37,) and np.all(np.isinf(empty))


def test_bad_arguments_are_refused():
    scene = rough_tunnel()
    d = ray_directions(scene.sensor)
    with pytest.raises(ValueError, match="permutation"):
        PacketCaster(scene.vertices, scene.faces, d, np.zeros(len(d), np.int64))
    with pytest.raises(ValueError, match="vertex"):
        PacketCaster(scene.vertices[:3], scene.faces, d)
    with pytest.raises(ValueError, match="ray_caster"):
        ToFSensor(scene, ray_caster="optix")


def test_a_scan_cast_ahead_is_the_scan_cast_then():
    """The next configuration's cast starts during this scan; a flight that goes on as planned takes it,
    one that turns elsewhere casts anew. Either way the scans are those of a sensor that never looks
    ahead, bit for bit (same seed, same scan sequence)."""
    scene = rough_tunnel()
    ahead, plain = ToFSensor(scene, seed=2), ToFSensor(scene, seed=2)
    path = [np.array([2.0 + 0.2 * k, 0.1, 1.2]) for k in range(6)]
    elsewhere = np.array([15.0, -0.5, 1.6])
    origins = [*path, elsewhere, path[0]]
    following = [*path[1:], path[3], path[0], None]  # the 6th scan expects path[3] but goes elsewhere
    for origin, nxt in zip(origins, following, strict=True):
        a = ahead.scan(origin, next_origin=nxt)
        b = plain.scan(origin)
        np.testing.assert_array_equal(a.endpoints, b.endpoints)
        np.testing.assert_array_equal(a.hit, b.hit)
    ahead.close()
    np.testing.assert_array_equal(ahead.scan(path[1]).endpoints, plain.scan(path[1]).endpoints)
    with pytest.raises(ValueError, match="next scan origin"):
        plain.scan(path[0], next_origin=np.array([np.nan, 0.0, 0.0]))


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="needs Linux's /proc")
def test_casters_share_one_embree_device():
    """A second Embree device starts a second task scheduler whose thread keeps a core busy; the console
    and the test suite make many sensors in one process, so all casters share one device."""
    scene = rough_tunnel()
    d = ray_directions(scene.sensor)[:64]
    first = PacketCaster(scene.vertices, scene.faces, d)
    threads = len(os.listdir("/proc/self/task"))
    others = [PacketCaster(scene.vertices, scene.faces, d) for _ in range(3)]
    assert len(os.listdir("/proc/self/task")) == threads
    np.testing.assert_array_equal(others[-1].cast(scene.start), first.cast(scene.start))
