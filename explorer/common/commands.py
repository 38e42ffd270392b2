"""The operator's commands to a flying mission: abort (stop where the drone is) and recall (come home
now). Another thread (the server's runner, a signal handler) sets them; the mission takes them between
two steps, so that no flight, map update or decision is cut in half."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from enum import StrEnum


class StopKind(StrEnum):
    ABORT = "abort"
    RECALL = "recall"
    STEP_LIMIT = "steps"
    BATTERY = "battery"  # the battery ran out in flight: the drone is down where it is


class MissionStop(Exception):
    """Raised at a step boundary when the mission must stop exploring: `kind` says why."""

    def __init__(self, kind: StopKind) -> None:
        super().__init__(kind.value)
        self.kind = kind


@dataclass
class OperatorCommands:
    """Abort and recall requests (thread-safe), and the hard cap on steps that ends any mission.
    `returning`: the drone is on its way home, where a recall has nothing more to say."""

    max_steps: int = 400
    abort: threading.Event = field(default_factory=threading.Event)
    recall: threading.Event = field(default_factory=threading.Event)
    returning: bool = False
    steps: int = 0

    def checkpoint(self) -> None:
        """A step boundary: raise MissionStop for a pending request or when the steps run out."""
        if self.abort.is_set():
            raise MissionStop(StopKind.ABORT)
        if self.recall.is_set() and not self.returning:
            raise MissionStop(StopKind.RECALL)
        self.steps += 1
        if self.steps > self.max_steps:
            raise MissionStop(StopKind.STEP_LIMIT)

    def stop_flying(self) -> bool:
        """Whether a flight under way should stop at its next configuration."""
        return self.abort.is_set() or (self.recall.is_set() and not self.returning)

    def abort_now(self) -> None:
        """After a flight stopped for a command: raise what the command asks (abort wins)."""
        self.checkpoint()
        raise MissionStop(StopKind.ABORT)
