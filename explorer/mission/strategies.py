"""The exploration strategies, swappable by name: `semantic` (the paper's App1: Algorithms 2 and 3),
`frontier` (App2) and `nearest` (classic frontier exploration). Each explores until it decides to
stop and says why; the mission then takes the drone home."""

from __future__ import annotations

from collections.abc import Callable, Generator
from dataclasses import dataclass

from explorer.common.events import Event
from explorer.common.results import EndReason
from explorer.errors import UnknownNameError
from explorer.knowledge import Reasoner, TourPlanner
from explorer.mission.baselines import frontier_strategy, nearest_strategy
from explorer.mission.high_level import semantic_strategy
from explorer.mission.memory import ExplorationMemory
from explorer.mission.policy import MissionPolicy
from explorer.planning import Robot
from explorer.world import WorldModel

Explore = Callable[[WorldModel, ExplorationMemory, Robot, MissionPolicy, Reasoner],
                   Generator[Event, None, EndReason]]


@dataclass(frozen=True)
class Strategy:
    """name: as the user chooses it; summary: one line; explore: runs the strategy until it stops;
    reasons_home: whether the way home is BestRgnHome's chain of regions (phi4)."""

    name: str
    summary: str
    explore: Explore
    reasons_home: bool


STRATEGY_REGISTRY: dict[str, Strategy] = {s.name: s for s in (
    Strategy("semantic", "the paper's method: regions, the semantic network and the reasoner (phi1-phi4)",
             lambda world, memory, robot, policy, reasoner: semantic_strategy(world, memory, robot, reasoner, policy),
             reasons_home=True),
    Strategy("frontier", "the paper's App2: the largest frontier cluster next, straight to the planner",
             lambda world, memory, robot, policy, reasoner: frontier_strategy(world, memory, robot, policy),
             reasons_home=False),
    Strategy("nearest", "classic frontier exploration: the frontier cluster nearest by path",
             lambda world, memory, robot, policy, reasoner: nearest_strategy(world, memory, robot, policy),
             reasons_home=False),
    Strategy("tour", "beyond the paper: clingo plans the tour through every candidate region (phi1 keeps "
                     "its safety rules), re-planned at every decision; under a budget, the most it can see",
             lambda world, memory, robot, policy, reasoner: semantic_strategy(
                 world, memory, robot, reasoner, policy, tour=TourPlanner(reasoner, policy.tour), pick_up=True),
             reasons_home=True),
)}


def strategy(name: str) -> Strategy:
    """The strategy registered as `name`; UnknownNameError lists the known names."""
    try:
        return STRATEGY_REGISTRY[name]
    except KeyError:
        raise UnknownNameError("strategy", name, list(STRATEGY_REGISTRY)) from None
