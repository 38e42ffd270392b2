"""The server-wide live feed: what every page hears about, whoever started the mission.

The runner thread (and the routes that change shared state: rules, interventions) publish short
notices here; each page holds one server-sent-event stream (`GET /api/feed`, routes_feed.py) that
reads them in order. Why a feed of its own beside a mission's event stream: a page opened before a
mission started (through the API, another page, a script) has no mission id to follow; the feed tells
it that one started, how it progresses and that it ended, and every page hears the same notices in the
same order, so two pages show the same state.

Notices are kept in a ring of `capacity` items with increasing sequence numbers; a stream that falls
further behind than the ring (a page asleep for minutes) is told to resynchronise (`lost`), and the
page reloads its state over REST. Kinds:

- `mission`: a mission started, changed state or ended (`{"id", "state", "scene", "strategy", ...}`,
  the MissionSummary).
- `status`: the flying mission's live status (`{"id", "status", "coverage": [t, c] | None}`), at most
  `STATUS_PERIOD_S` apart.
- `decision`: the reasoner decided (`{"id", "decision"}`).
- `graph`: the flying mission's semantic graph changed (`{"id", "time_s"}`; the page fetches it).
- `intervention`: an operator's intervention was queued, applied or refused (`{"id", ...}`).
- `rules`: the rules in use changed (`{"source", "operator_rules"}`).
"""

from __future__ import annotations

import secrets
import threading
from collections import deque
from dataclasses import dataclass
from typing import Any

STATUS_PERIOD_S = 0.25  # wall seconds between two status notices of the flying mission


@dataclass(frozen=True)
class Notice:
    """One feed item: `seq` (1, 2, ...), `kind` (see the module doc), `data` (JSON-ready)."""

    seq: int
    kind: str
    data: dict[str, Any]


class Feed:
    """A thread-safe ring of notices. `publish` from any thread; `since` from the stream routes."""

    def __init__(self, capacity: int = 2000) -> None:
        self.boot = secrets.token_hex(4)  # tells a page's Last-Event-ID from another run of the server
        self._items: deque[Notice] = deque(maxlen=capacity)
        self._seq = 0
        self._lock = threading.Lock()

    @property
    def last_seq(self) -> int:
        return self._seq

    def publish(self, kind: str, data: dict[str, Any]) -> int:
        """Append a notice; returns its sequence number."""
        with self._lock:
            self._seq += 1
            self._items.append(Notice(self._seq, kind, data))
            return self._seq

    def since(self, seq: int) -> tuple[list[Notice], bool]:
        """(the notices after `seq`, whether some were lost: the ring no longer holds the next one)."""
        with self._lock:
            if not self._items or seq >= self._seq:
                return [], False
            first = self._items[0].seq
            lost = seq + 1 < first
            start = max(seq + 1, first) - first
            return list(self._items)[start:], lost
