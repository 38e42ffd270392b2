"""Rules from an operator, checked within bounds: clingo grounds a rules text in a child process with a
time and a memory limit, so that a text such as `a(1..100000000).` is refused with a message instead
of holding the server's thread and eating its memory (grounding cannot be interrupted from Python)."""

from __future__ import annotations

import atexit
import multiprocessing
import resource
import threading
from dataclasses import dataclass

from explorer.knowledge.reasoner import RuleError, _check_program

_ONE_AT_A_TIME = threading.Lock()  # many requests at once wait in turn: one child's memory at the most


@dataclass(frozen=True)
class RuleCheckLimits:
    """time_s: wall seconds for the child to start and ground the text (the start, importing clingo,
    takes about a second on a loaded machine); memory_bytes: the child's address space."""

    time_s: float = 15.0
    memory_bytes: int = 2 << 30


def _limit_memory(memory_bytes: int) -> None:
    resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))


def _check_in_child(text: str, source: str) -> tuple[str, int | None] | None:
    try:
        _check_program([text], source=source)
    except RuleError as exc:
        return exc.message, exc.line
    except MemoryError:
        return "grounding the rules needs more memory than the limit", None
    return None


def check_rules_bounded(text: str, source: str = "rules", limits: RuleCheckLimits | None = None) -> None:
    """Raise RuleError when clingo refuses `text`, or when grounding it on no facts takes longer than
    `limits.time_s` or more memory than `limits.memory_bytes`."""
    limits = limits or RuleCheckLimits()
    with _ONE_AT_A_TIME:
        _check_bounded(text, source, limits)


_POOL: list = []  # the checking child, started once and kept (a start costs about a second)


def _close_pool() -> None:
    """End the checking child before the interpreter tears down (a pool left to its finaliser then
    prints a traceback)."""
    while _POOL:
        pool = _POOL.pop()
        pool.terminate()
        pool.join()


def _check_bounded(text: str, source: str, limits: RuleCheckLimits) -> None:
    if not _POOL:
        context = multiprocessing.get_context("spawn")
        _POOL.append(context.Pool(1, initializer=_limit_memory, initargs=(limits.memory_bytes,)))
        atexit.register(_close_pool)
    pool = _POOL[0]
    answer = pool.apply_async(_check_in_child, (text, source))
    try:
        refused = answer.get(limits.time_s)
    except multiprocessing.TimeoutError:
        _POOL.clear()  # the child is busy grounding: end it; the next check starts a new one
        pool.terminate()
        pool.join()
        raise RuleError(f"grounding the rules took longer than {limits.time_s:g} s (the limit)", None,
                        source) from None
    if refused is not None:
        raise RuleError(refused[0], refused[1], source)
