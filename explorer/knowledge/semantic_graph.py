"""The semantic network of section IV: what the robot knows about the mine, as nodes and links.

Nodes follow the paper's templates: one Agent (the robot, ``rob``), Regions, and the Vision and Gas
values they link to. Links are the paper's predicates: ``loc(rob, rgn)``, ``conn(rgnX, rgnY)``,
``exp(rgn, explored|notExplored)``, ``gas(rgn, value)``, ``vis(rgn, value)``, ``visit(rgnX, rgnY)``
(derived: rgnX explored and adjacent to rgnY) and the reasoner's conclusions ``succ``, ``best``,
``bestNeigh``, ``bestHome`` (stored with :meth:`SemanticGraph.set_derived` so the console can show
them).

The graph is built incrementally, as in Algorithms 2 and 3: :func:`InitGraph` when the mission
starts, :func:`AddNode` / :func:`AddEdge` when a new region entrance is seen, :func:`UpdateGraph` when
a region is explored. A hazard value nobody has reported is ``unknown`` -- never ``clear``: the
mission reports ``clear`` / ``notFlammable`` for a region once its entrance was observed without a
hazard, and φ1 rejects a region whose vision or gas is still unknown.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from enum import StrEnum

ROBOT_ID = "rob"
_ID_RE = re.compile(r"^[a-z][A-Za-z0-9_]*$")


class Vision(StrEnum):
    """Vision values a sensor can report for a region (``vis(rgn, value)``)."""

    CLEAR = "clear"
    FOG = "fog"
    DUST = "dust"
    SMOKE = "smoke"
    DIRT = "dirt"
    UNKNOWN = "unknown"


class Gas(StrEnum):
    """Gas values a sensor can report for a region (``gas(rgn, value)``)."""

    FLAMMABLE = "flammable"
    NOT_FLAMMABLE = "notFlammable"
    UNKNOWN = "unknown"


class Exploration(StrEnum):
    """The exploration value of a region (``exp(rgn, value)``)."""

    EXPLORED = "explored"
    NOT_EXPLORED = "notExplored"


REGION_TYPES = ("branch", "void", "entry")


def check_id(name: str) -> str:
    """Ids become clingo constants, so they must start with a lower-case letter (``rgn7``)."""
    if not _ID_RE.match(name):
        raise ValueError(f"region id {name!r} must match {_ID_RE.pattern} (it becomes a clingo constant)")
    return name


@dataclass
class RegionNode:
    """One Region node with its attributes.

    `entrance_width_m`: width of its narrowest known entrance, metres (fSize); `centroid`: (3,) metres,
    world frame; `volume_m3`: free volume known so far; times are mission seconds
    (`explored_time_s` is None while unexplored); `home`: the region the robot started in.
    """

    id: str
    type: str = "branch"
    entrance_width_m: float = 0.0
    centroid: tuple[float, float, float] = (0.0, 0.0, 0.0)
    volume_m3: float = 0.0
    discovered_time_s: float = 0.0
    explored_time_s: float | None = None
    home: bool = False
    exp: Exploration = Exploration.NOT_EXPLORED
    vision: Vision = Vision.UNKNOWN
    gas: Gas = Gas.UNKNOWN

    def __post_init__(self) -> None:
        check_id(self.id)
        if self.type not in REGION_TYPES:
            raise ValueError(f"region {self.id}: type {self.type!r} is not one of {REGION_TYPES}")
        self.centroid = tuple(float(c) for c in self.centroid)  # type: ignore[assignment]
        if len(self.centroid) != 3:
            raise ValueError(f"region {self.id}: centroid needs 3 coordinates, got {self.centroid}")
        self.entrance_width_m = float(self.entrance_width_m)
        self.volume_m3 = float(self.volume_m3)
        self.discovered_time_s = float(self.discovered_time_s)
        if self.explored_time_s is not None:
            self.explored_time_s = float(self.explored_time_s)
        self.exp = Exploration(self.exp)
        self.vision = Vision(self.vision)
        self.gas = Gas(self.gas)

    @property
    def explored(self) -> bool:
        return self.exp is Exploration.EXPLORED


@dataclass
class SemanticGraph:
    """The semantic network: regions, their connections, the robot and the derived links.

    `connections`: undirected conn links as frozensets of two region ids; `robot_region`: the region
    of ``loc(rob, rgn)`` (None before the first one is known); `robot_diameter_m`: fDim(rob);
    `derived`: the reasoner's last conclusions as (predicate, (args...)) tuples, e.g.
    ("best", ("rgn7", "rgn6")).
    """

    robot_diameter_m: float = 0.6
    regions: dict[str, RegionNode] = field(default_factory=dict)
    connections: set[frozenset[str]] = field(default_factory=set)
    robot_region: str | None = None
    derived: list[tuple[str, tuple[str, ...]]] = field(default_factory=list)

    # -- construction (the paper's InitGraph / AddNode / AddEdge / UpdateGraph) ---------------------

    @classmethod
    def init_graph(cls, home: RegionNode, robot_diameter_m: float) -> SemanticGraph:
        """InitGraph: the start region (home, where the robot is) and the robot."""
        graph = cls(robot_diameter_m=float(robot_diameter_m))
        home.home = True
        graph.add_node(home)
        graph.set_robot_location(home.id)
        return graph

    def add_node(self, region: RegionNode) -> None:
        """AddNode: a new region (seen through its entrance). An existing id is replaced."""
        self.regions[region.id] = region

    add_region = add_node

    def add_edge(self, a: str, b: str) -> None:
        """AddEdge: conn(a, b) (and conn(b, a)); both regions must exist."""
        for name in (a, b):
            if name not in self.regions:
                raise KeyError(f"add_edge: unknown region {name!r}")
        if a == b:
            raise ValueError(f"add_edge: a region is not connected to itself ({a})")
        self.connections.add(frozenset((a, b)))

    def remove_node(self, region_id: str) -> None:
        """Drop a region and its links (e.g. when the map merged it into another)."""
        self.regions.pop(region_id, None)
        self.connections = {c for c in self.connections if region_id not in c}
        if self.robot_region == region_id:
            self.robot_region = None

    def update_graph(self, region_id: str, explored_time_s: float | None = None,
                     vision: Vision | str | None = None, gas: Gas | str | None = None,
                     volume_m3: float | None = None) -> None:
        """UpdateGraph: region explored (when `explored_time_s` is given) and/or hazards reported."""
        region = self._region(region_id)
        if explored_time_s is not None:
            region.exp = Exploration.EXPLORED
            region.explored_time_s = float(explored_time_s)
        if vision is not None:
            region.vision = Vision(vision)
        if gas is not None:
            region.gas = Gas(gas)
        if volume_m3 is not None:
            region.volume_m3 = float(volume_m3)

    def set_explored(self, region_id: str, time_s: float) -> None:
        self.update_graph(region_id, explored_time_s=time_s)

    def set_vision(self, region_id: str, vision: Vision | str) -> None:
        self.update_graph(region_id, vision=vision)

    def set_gas(self, region_id: str, gas: Gas | str) -> None:
        self.update_graph(region_id, gas=gas)

    def set_robot_location(self, region_id: str) -> None:
        """loc(rob, region_id)."""
        self._region(region_id)
        self.robot_region = region_id

    def set_derived(self, links: list[tuple[str, tuple[str, ...]]]) -> None:
        """Store the reasoner's conclusions (succ, best, bestNeigh, bestHome) on the graph."""
        self.derived = list(links)

    # -- queries ------------------------------------------------------------------------------------

    @property
    def home_region(self) -> str | None:
        return next((r.id for r in self.regions.values() if r.home), None)

    def neighbours(self, region_id: str) -> list[str]:
        return sorted(next(iter(c - {region_id})) for c in self.connections if region_id in c)

    def edges(self) -> list[tuple[str, str]]:
        """The conn links once each, as sorted (a, b) pairs in a stable order."""
        return sorted(tuple(sorted(c)) for c in self.connections)  # type: ignore[misc]

    def visit_links(self) -> list[tuple[str, str]]:
        """visit(x, y): x explored and adjacent to y (both directions of every conn link)."""
        out = []
        for a, b in self.edges():
            if self.regions[a].explored:
                out.append((a, b))
            if self.regions[b].explored:
                out.append((b, a))
        return out

    def predicates(self) -> list[str]:
        """Every link as a predicate string, in the paper's notation (sorted, for display)."""
        out: list[str] = []
        if self.robot_region is not None:
            out.append(f"loc({ROBOT_ID},{self.robot_region})")
        for a, b in self.edges():
            out += [f"conn({a},{b})", f"conn({b},{a})"]
        for r in self.regions.values():
            out += [f"exp({r.id},{r.exp.value})", f"vis({r.id},{r.vision.value})", f"gas({r.id},{r.gas.value})"]
        out += [f"visit({a},{b})" for a, b in self.visit_links()]
        out += [f"{name}({','.join(args)})" for name, args in self.derived]
        return sorted(out)

    def _region(self, region_id: str) -> RegionNode:
        try:
            return self.regions[region_id]
        except KeyError:
            raise KeyError(f"unknown region {region_id!r}") from None


def InitGraph(home: RegionNode, robot_diameter_m: float) -> SemanticGraph:  # noqa: N802 (paper's name)
    """Algorithm 3, line 3."""
    return SemanticGraph.init_graph(home, robot_diameter_m)


def AddNode(graph: SemanticGraph, region: RegionNode) -> SemanticGraph:  # noqa: N802
    """Algorithm 2, line 7."""
    graph.add_node(region)
    return graph


def AddEdge(graph: SemanticGraph, a: str, b: str) -> SemanticGraph:  # noqa: N802
    """Algorithm 2, line 8."""
    graph.add_edge(a, b)
    return graph


def UpdateGraph(graph: SemanticGraph, region_id: str, explored_time_s: float | None = None,  # noqa: N802
                vision: Vision | str | None = None, gas: Gas | str | None = None) -> SemanticGraph:
    """Algorithm 2, line 13: the region is explored (and its hazards as last reported)."""
    graph.update_graph(region_id, explored_time_s=explored_time_s, vision=vision, gas=gas)
    return graph
