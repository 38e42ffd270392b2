"""Driving the mission's generators in tests: they yield events and return a result."""

from __future__ import annotations

from collections.abc import Generator
from typing import Any


def drive(gen: Generator[Any, None, Any]) -> tuple[list[Any], Any]:
    """Run `gen` to its end: (the events it yielded, the value it returned)."""
    events = []
    while True:
        try:
            events.append(next(gen))
        except StopIteration as stop:
            return events, stop.value
