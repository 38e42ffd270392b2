"""Drone bookkeeping: time, battery, path length, home."""

from __future__ import annotations

import numpy as np
import pytest

from explorer.scene.model import RobotSpec
from explorer.sim import Drone


def make_drone(**kw) -> Drone:
    return Drone(np.array([0.0, 0.0, 1.5]), RobotSpec(max_speed_mps=2.0, endurance_s=100.0), **kw)


def test_starts_full_at_home():
    drone = make_drone()
    assert drone.battery_remaining_s == 100.0 and not drone.battery_empty
    assert drone.flight_time_s == drone.hover_time_s == drone.path_length_m == 0.0
    assert drone.at_home() and drone.home is not drone.position
    np.testing.assert_array_equal(drone.home, [0.0, 0.0, 1.5])


def test_move_drains_by_distance_over_speed():
    drone = make_drone()
    seconds = drone.move_to(np.array([3.0, 4.0, 1.5]))
    assert seconds == pytest.approx(2.5)  # 5 m at 2 m/s
    assert drone.flight_time_s == pytest.approx(2.5) and drone.path_length_m == pytest.approx(5.0)
    assert drone.battery_remaining_s == pytest.approx(97.5)
    np.testing.assert_array_equal(drone.position, [3.0, 4.0, 1.5])
    assert not drone.at_home() and drone.at_home(tol_m=5.0)
    assert drone.distance_to_home_m() == pytest.approx(5.0)
    assert drone.move_to([3.0, 4.0, 2.5], speed_mps=0.5) == pytest.approx(2.0)


def test_hover_drains_like_flight_and_totals_add_up():
    drone = make_drone()
    drone.move_to([10.0, 0.0, 1.5])
    drone.hover(7.0)
    drone.follow(np.array([[10.0, 0.0, 1.5], [10.0, 6.0, 1.5], [0.0, 0.0, 1.5]]))
    assert drone.hover_time_s == pytest.approx(7.0)
    flown = 10.0 + 6.0 + np.hypot(10.0, 6.0)
    assert drone.path_length_m == pytest.approx(flown)
    assert drone.flight_time_s == pytest.approx(flown / 2.0)
    assert drone.airborne_time_s == pytest.approx(flown / 2.0 + 7.0)
    assert drone.battery_remaining_s == pytest.approx(100.0 - drone.airborne_time_s)
    assert drone.at_home()


def test_battery_runs_out_and_stays_at_zero():
    drone = make_drone()
    drone.hover(99.0)
    drone.move_to([10.0, 0.0, 1.5])  # needs 5 s, has 1 s
    assert drone.battery_remaining_s == 0.0 and drone.battery_empty


def test_custom_home():
    drone = make_drone(home=np.array([1.0, 0.0, 1.5]))
    assert drone.at_home(tol_m=1.0) and not drone.at_home(tol_m=0.5)


@pytest.mark.parametrize(
    "misuse",
    [
        lambda d: d.hover(-1.0),
        lambda d: d.hover(float("nan")),
        lambda d: d.move_to([1.0, 2.0]),
        lambda d: d.move_to([np.inf, 0.0, 0.0]),
        lambda d: d.move_to([1.0, 0.0, 1.5], speed_mps=3.0),
        lambda d: d.travel_time_s(-1.0),
        lambda d: d.at_home(-0.1),
        lambda d: d.follow(np.zeros((3, 2))),
    ],
)
def test_misuse_raises(misuse):
    with pytest.raises(ValueError):
        misuse(make_drone())


def test_bad_spec_raises():
    with pytest.raises(ValueError):
        Drone(np.zeros(3), RobotSpec(max_speed_mps=0.0))
