"""A flown mission is freed by reference counting alone: none of its objects waits for the cyclic
garbage collector. What a cycle holds (a map's blocks, some MB) stays until the next full collection,
which comes only now and then; a long-running server's memory grew by about a map a mission."""

from __future__ import annotations

import gc


def test_a_flown_mission_leaves_no_cyclic_garbage(fly):
    gc.collect()
    gc.set_debug(gc.DEBUG_SAVEALL)  # whatever a collection finds is kept in gc.garbage, to be named
    try:
        mission, events = fly("corridor")
        assert events[-1].kind == "end"
        del mission, events
        gc.collect()
        cyclic = sorted({f"{type(o).__module__}.{type(o).__qualname__}" for o in gc.garbage
                         if type(o).__module__.startswith("explorer")})
    finally:
        gc.set_debug(0)
        gc.garbage.clear()
        gc.collect()
    assert cyclic == []
