"""A short soak: many missions in one server leave nothing behind, not even garbage that only the cyclic
collector would free. The long one (200 real missions, memory flat within 5 %) is
benchmarks/soak_console.py; its figures are in docs/reliability.md."""

from __future__ import annotations

import gc

import pytest
from console_fixtures import make_client, scripted, wait_until_ended  # noqa: F401 (fixtures)

from server.runner import release_free_memory


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) / 1024 for line in f if line.startswith("VmRSS:"))


def _fly(c, n: int, scene: str = "tjunction", **body) -> None:
    for i in range(n):
        r = c.post("/api/missions", json={"scene": scene if i % 2 else "corridor", "seed": i % 5, **body})
        assert r.status_code == 201, r.text
        mission_id = r.json()["id"]
        assert wait_until_ended(c, mission_id)["state"] == "finished"
        assert c.get(f"/api/missions/{mission_id}/events").text.rstrip().endswith("data: {}")


def test_many_missions_leave_no_python_objects_behind(make_client):  # noqa: F811
    c = make_client(factory=scripted(steps=10))
    _fly(c, 6)
    gc.collect()
    before = len(gc.get_objects())
    _fly(c, 16)
    gc.collect()
    after = len(gc.get_objects())
    assert after - before < 0.01 * before, (before, after)  # a leak of one object per event would be 10,000s


def test_releasing_free_memory_is_safe_to_call():
    release_free_memory()
    release_free_memory()


@pytest.mark.slow
def test_real_missions_keep_memory_flat_and_leave_no_cyclic_garbage(make_client):  # noqa: F811
    from server.runner import real_mission

    c = make_client(factory=real_mission)
    _fly(c, 3, speed=0)
    baseline = _rss_mb()
    _fly(c, 8, speed=0)
    assert _rss_mb() < 1.02 * baseline, (baseline, _rss_mb())  # a map a mission kept would be 1-2 MB each
    gc.collect()
    gc.set_debug(gc.DEBUG_SAVEALL)  # what a collection finds is kept in gc.garbage, to be named
    try:
        _fly(c, 2, speed=0)
        gc.collect()
        cyclic = sorted({f"{type(o).__module__}.{type(o).__qualname__}" for o in gc.garbage
                         if type(o).__module__.split(".")[0] in ("explorer", "server")})
    finally:
        gc.set_debug(0)
        gc.garbage.clear()
        gc.collect()
    assert cyclic == []  # a mission's objects go by reference counting, not at a rare full collection
