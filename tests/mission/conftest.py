from pathlib import Path

import pytest

from explorer.mission import Mission, MissionConfig
from explorer.scene import load_scene

CROSSROADS = Path(__file__).parent / "scenes" / "crossroads"


def fly(scene_name_or_path, **config) -> tuple[Mission, list]:
    """A whole mission in deterministic mode (fixed think time); returns it and its events."""
    config.setdefault("think_time_s", 0.05)
    mission = Mission(load_scene(scene_name_or_path), MissionConfig(**config))
    events = list(mission.run())
    return mission, events


@pytest.fixture(name="fly")
def fly_fixture():
    return fly


@pytest.fixture(scope="session")
def crossroads_mission():
    return fly(CROSSROADS)


@pytest.fixture(scope="session")
def tjunction_mission():
    return fly("tjunction")
