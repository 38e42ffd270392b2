"""Abort (stop now) and recall (come home now) taken mid-flight, between steps."""

import threading

from explorer.common.events import EndEvent, MoveEvent
from explorer.mission import Mission, MissionConfig
from explorer.scene import load_scene


def _fly_until_moves(mission: Mission, moves: int):
    events = []
    it = mission.run()
    for event in it:
        events.append(event)
        if sum(isinstance(e, MoveEvent) for e in events) >= moves:
            break
    return it, events


def test_abort_stops_the_mission_where_the_drone_is():
    mission = Mission(load_scene("tjunction"), MissionConfig(think_time_s=0.05))
    it, events = _fly_until_moves(mission, 15)
    mission.request_abort()
    mission.request_abort()  # idempotent
    rest = list(it)
    end = rest[-1]
    assert isinstance(end, EndEvent) and end.reason == "aborted"
    assert sum(isinstance(e, MoveEvent) for e in rest) <= 1
    assert mission.state.finished


def test_recall_from_another_thread_brings_the_drone_home(tjunction_mission):
    mission = Mission(load_scene("tjunction"), MissionConfig(think_time_s=0.05))
    it, events = _fly_until_moves(mission, 10)
    threading.Thread(target=mission.request_recall).start()
    rest = list(it)
    end = rest[-1]
    assert isinstance(end, EndEvent)
    assert end.reason == "recalled"
    assert end.returned_home
    full, _ = tjunction_mission
    assert mission.metrics().path_length_m < full.metrics().path_length_m
    assert mission.metrics().exploration_time_s < full.metrics().exploration_time_s
