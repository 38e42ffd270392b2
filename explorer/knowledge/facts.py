"""The reasoner's input facts as tables, and how they reach clingo without its text parser.

One table per input predicate: ``"name/arity"`` -> the argument lists of its facts as clingo text
(``"region/6"`` -> ``["rgn1,entry,explored,clear,notFlammable,123", ...]``; lengths and costs in
integer centimetres). The same tables give the fact text (``graph_to_facts``,
``costs_to_facts``, ``Reasoner.program``) and the facts of a decision, so the two cannot
drift apart.

Why not hand clingo the text: parsing ~650 fact statements took ~3 ms of a ~10 ms decision on 200
regions (benchmarks/bench_reasoner.py), because every statement goes through clingo's whole rule
pipeline. Instead :data:`FEEDER_RULES` defines each input predicate by one rule whose body calls
``@facts("name/arity")``; :class:`FactFeed` answers it with one ``clingo.parse_term`` of the whole
table (a single term parse, ~0.3 ms for all tables). clingo grounds those rules to plain facts, so
the rules in rules.lp see exactly what the text would have given them.
"""

from __future__ import annotations

import math

import clingo

from explorer.knowledge.costs import RegionCosts
from explorer.knowledge.semantic_graph import ROBOT_ID, SemanticGraph

FactRows = dict[str, list[str]]
"""``"name/arity"`` -> argument lists of that predicate's facts, as clingo text without parentheses."""

# Every predicate the reasoner feeds, with its program part (route facts come after the base part).
_BASE_INPUT = (("fdim", 2), ("loc", 2), ("region", 6), ("home", 1), ("conn", 2), ("cost", 3), ("dist", 2),
               ("unreachable", 1), ("battery_pct", 1), ("worth", 2), ("flown", 1), ("query", 1))
_ROUTE_INPUT = (("route_cost", 2), ("route_parent", 2))
_TOUR_INPUT = (("tcost", 3), ("tworth", 2), ("afford", 1), ("nn", 2), ("tkept", 2))


def _feeder_rule(name: str, arity: int) -> str:
    args = ",".join(f"X{i}" for i in range(arity))
    return f'{name}({args}) :- ({args}) = @facts("{name}/{arity}").'


FEEDER_RULES = "\n".join(["#program base.", *(_feeder_rule(n, a) for n, a in _BASE_INPUT),
                          "#program routes.", *(_feeder_rule(n, a) for n, a in _ROUTE_INPUT),
                          "#program tour.", *(_feeder_rule(n, a) for n, a in _TOUR_INPUT)])
"""clingo rules that turn the tables of a :class:`FactFeed` into facts (ground with it as context)."""


def metres_to_cm(value_m: float) -> int:
    """Lengths travel to clingo as non-negative integer centimetres."""
    return max(0, int(round(float(value_m) * 100.0)))


def graph_rows(graph: SemanticGraph, edges: list[tuple[str, str]] | None = None) -> FactRows:
    """fdim/2, loc/2, region/6, home/1 and conn/2 (once per pair) for `graph`; `edges` is
    ``graph.edges()`` when the caller already has it."""
    regions = graph.regions.values()
    return {
        "fdim/2": [f"{ROBOT_ID},{metres_to_cm(graph.robot_diameter_m)}"],
        "loc/2": [f"{ROBOT_ID},{graph.robot_region}"] if graph.robot_region is not None else [],
        "region/6": [f"{r.id},{r.type},{r.exp.value},{r.vision.value},{r.gas.value},"
                     f"{metres_to_cm(r.entrance_width_m)}" for r in regions],
        "home/1": [r.id for r in regions if r.home],
        "conn/2": [f"{a},{b}" for a, b in (graph.edges() if edges is None else edges)],
    }


def edge_costs_cm(graph: SemanticGraph, costs: RegionCosts,
                  edges: list[tuple[str, str]] | None = None) -> dict[tuple[str, str], int]:
    """(a, b) -> cost in cm for every conn pair of ``graph.edges()`` (the numbers of cost/3)."""
    return {(a, b): metres_to_cm(costs.edge_cost(graph, a, b))
            for a, b in (graph.edges() if edges is None else edges)}


def cost_rows(graph: SemanticGraph, costs: RegionCosts, edge_cm: dict[tuple[str, str], int]) -> FactRows:
    """cost/3 (once per conn pair), dist/2 and unreachable/1 for the regions of
    `costs.robot_to_region_m` that are in `graph`, battery_pct/1, and worth/2 (the positive ones of
    `costs.frontier_worth_m` in `graph`), flown/1 (`costs.flown_regions` in `graph`)."""
    dist, unreachable = [], []
    for region_id, metres in costs.robot_to_region_m.items():
        if region_id not in graph.regions:
            continue
        if math.isfinite(metres):
            dist.append(f"{region_id},{metres_to_cm(metres)}")
        else:
            unreachable.append(region_id)
    battery = [] if costs.battery_pct is None else [str(int(round(costs.battery_pct)))]
    worth = [f"{rid},{metres_to_cm(m)}" for rid, m in costs.frontier_worth_m.items()
             if rid in graph.regions and metres_to_cm(m) > 0]
    return {"cost/3": [f"{a},{b},{cm}" for (a, b), cm in edge_cm.items()], "dist/2": dist,
            "unreachable/1": unreachable, "battery_pct/1": battery, "worth/2": worth,
            "flown/1": [rid for rid in costs.flown_regions if rid in graph.regions]}


def costs_to_facts(graph: SemanticGraph, costs: RegionCosts) -> str:
    """``cost/3`` for every conn edge (once; the rules make it symmetric), ``dist/2`` / ``unreachable/1``
    for the regions in `robot_to_region_m`, ``battery_pct/1``, ``worth/2`` and the extra facts."""
    text = render_facts(cost_rows(graph, costs, edge_costs_cm(graph, costs)))
    return text + "".join(fact.strip() + "\n" for fact in costs.extra_facts)


def render_facts(rows: FactRows) -> str:
    """The tables as fact text, one fact a line, in table order (ends with a newline when non-empty)."""
    lines = []
    for key, table in rows.items():
        head, tail = key.split("/")[0] + "(", ")."
        lines += [head + args + tail for args in table]
    return "\n".join(lines) + "\n" if lines else ""


_MEMO_LIMIT = 100_000
# Row text -> its clingo term, one memo for the rows of 1-ary tables (a plain term) and one for the
# others (a tuple): the same rows come back decision after decision, and clingo symbols are
# interned for the life of the process, so a dict lookup replaces most of the parsing.
_TERMS: tuple[dict[str, clingo.Symbol], dict[str, clingo.Symbol]] = ({}, {})
_TEXT: dict[clingo.Symbol, str] = {}


class FactFeed:
    """clingo context for :data:`FEEDER_RULES`: ``@facts("name/arity")`` gives that table's rows.

    `rows` may be replaced between grounding steps (the route facts are computed after the base
    part is ground). Rows not seen before are parsed in one ``clingo.parse_term`` per table."""

    def __init__(self, rows: FactRows) -> None:
        self.rows = rows

    def facts(self, signature: clingo.Symbol) -> list[clingo.Symbol]:
        key = signature.string
        table = self.rows.get(key)
        if not table:
            return []
        unary = key.endswith("/1")
        terms = _TERMS[0 if unary else 1]
        new = [row for row in dict.fromkeys(table) if row not in terms]
        if new:
            if len(terms) + len(new) > _MEMO_LIMIT:
                terms.clear()
                new = list(dict.fromkeys(table))
            text = f"f({','.join(new)})" if unary else f"f(({'),('.join(new)}))"
            terms.update(zip(new, clingo.parse_term(text).arguments, strict=True))
        return [terms[row] for row in table]


def symbol_text(symbol: clingo.Symbol) -> str:
    """``str(symbol)``, remembered: the same atoms come back decision after decision
    (``rejected(rgn5,explored)``), and a dict lookup (clingo's hash and equality) is ~10x cheaper
    than clingo's to-string."""
    text = _TEXT.get(symbol)
    if text is None:
        if len(_TEXT) >= _MEMO_LIMIT:
            _TEXT.clear()
        text = _TEXT[symbol] = str(symbol)
    return text
