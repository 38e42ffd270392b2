"""The high-level reasoner of section VII: NextBestRgn (φ2, else φ3) and BestRgnHome (φ4).

The logic lives in ``rules.lp`` (φ1-φ4 and the explanations); this module hands clingo the graph
and the costs as facts, and reads the answer back as a :class:`Decision`. One decision is two
grounding steps on a fresh ``clingo.Control``: the ``base`` part decides candidates, rejections, φ2
and which regions a route may use and reach (trav/1, target/1); then Python computes fMinNeigh /
fMinCost over exactly those regions (routes.py, one shortest-path tree) and the ``routes`` part
chooses among them (φ3, φ4) and derives the chosen route from the tree.

Speed (benchmarks/bench_reasoner.py, 200 regions, 2-core shared machine, quiet): 6.3-6.7 ms median
a decision (φ2, φ3 and φ4 alike), 7.7-7.9 ms for the first decision on a graph the process has never
seen; 50 regions 3.3-3.5 ms, 500 regions 13-14 ms. The revision before (6d29b26) took 9.5-10.3 ms:
1.55-1.6x (first decision 1.4x), measured alternately by ``bench_reasoner.py --before 6d29b26``.
Under load (load average ~4 on the 2 cores) both roughly double: ~10.6 ms now, 15-18 ms before.
Where the time went and what changed: the rules are parsed once per rule set and handed to each
Control as AST (clingo.ast.ProgramBuilder: ~0.25 ms instead of ~0.6 ms); the facts are not parsed
as text (~2.8 ms on 200 regions) but fed as tables through one ``@facts`` call per predicate
(facts.py: ~1.4 ms, ~0.9 ms with remembered rows); the routes arrive as one shortest-path tree
(route_parent/2) instead of every step of every candidate's route, and the goal is chosen with
``#min`` instead of comparing every pair of targets; atom texts are remembered across decisions
(clingo symbols are interned; ~0.25 µs a lookup against ~3 µs a to-string). Most of what is left
is clingo preparing and grounding the rules on a fresh Control (~1.3 ms even on one region, ~3 ms
on 200 regions: ~3000 atoms).

Operator rules are added with :meth:`Reasoner.add_rules`. They are clingo rules read after rules.lp
and may use its extension points (``avoid(R, Why)``, ``avoid_route(R, Why)``, ``penalty(R, C)``) and
the mission's facts (``battery_pct(N)``, the graph predicates). A rule file that clingo refuses
raises :class:`RuleError` with clingo's message and line; the reasoner keeps the rules it had.
See ``examples/avoid_dust_low_battery.lp``.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import clingo
from clingo import ast

from explorer.common.clock import compute_time
from explorer.knowledge.costs import RegionCosts
from explorer.knowledge.decision import Decision, Rejection, parse_rejections
from explorer.knowledge.facts import (
    FEEDER_RULES,
    FactFeed,
    FactRows,
    cost_rows,
    costs_to_facts,
    edge_costs_cm,
    graph_rows,
    symbol_text,
)
from explorer.knowledge.routes import route_tree
from explorer.knowledge.semantic_graph import SemanticGraph
from explorer.knowledge.serialize import graph_to_facts
from explorer.log import get_logger

log = get_logger(__name__)

RULES_PATH = Path(__file__).with_name("rules.lp")
_LOCATION_RE = re.compile(r"<(?:string|block)>:(\d+):(\d+)")
_DERIVED = ("succ", "best", "bestNeigh", "bestHome")
_EXPLAINING = ("rejected", "chosen", "beaten", "deferred")


class RuleError(ValueError):
    """A rule text clingo refused: `message` is clingo's, `line` the 1-based line in that text (None
    when clingo named none), `source` the file or "<string>"."""

    def __init__(self, message: str, line: int | None, source: str = "<string>") -> None:
        self.message = message
        self.line = line
        self.source = source
        super().__init__(f"{source}:{line}: {message}" if line else f"{source}: {message}")


class Reasoner:
    """Runs rules.lp (or `rules_path`) plus operator rules on a graph and its costs."""

    def __init__(self, rules_path: str | Path | None = None, extra_rules: list[str] | tuple[str, ...] = ()) -> None:
        path = Path(rules_path) if rules_path is not None else RULES_PATH
        self.rules_path = path
        self._base = path.read_text()
        self._operator: list[str] = []
        self._parsed: list[ast.AST] | None = None  # see statements
        _check_program([self._base], source=str(path))
        for text in extra_rules:
            self.add_rules(text)

    @property
    def operator_rules(self) -> list[str]:
        return list(self._operator)

    def add_rules(self, rules: str | Path) -> None:
        """Add operator rules (clingo text, or a path to a .lp file). Raises RuleError (and keeps the
        rules it had) when clingo refuses them."""
        source = "<string>"
        if isinstance(rules, Path) or (isinstance(rules, str) and rules.endswith(".lp") and "\n" not in rules
                                       and Path(rules).is_file()):
            source = str(rules)
            rules = Path(rules).read_text()
        _check_program([self._base, *self._operator, rules], source=source)
        self._operator.append(rules)
        self._parsed = None
        log.info("operator rules added from %s (%d rule texts now)", source, len(self._operator))

    @property
    def rules_text(self) -> str:
        """The rules in use in place of rules.lp (rules.lp's text unless replaced)."""
        return self._base

    def replace_rules(self, text: str, source: str = "<rules>") -> None:
        """Use `text` in place of rules.lp (the operator rules stay). Raises RuleError with clingo's
        message and the line in `text`, and keeps the rules it had, when clingo refuses them."""
        _check_program([text], source=source)
        self._base = text
        self._parsed = None
        log.info("rules replaced from %s (%d lines)", source, text.count("\n") + 1)

    def clear_rules(self) -> None:
        """Drop every operator rule (back to rules.lp alone)."""
        self._operator.clear()
        self._parsed = None

    # -- Algorithm 3 ---------------------------------------------------------------------------------

    def next_best_region(self, graph: SemanticGraph, costs: RegionCosts | None = None) -> Decision:
        """NextBestRgn: BR if φ2 holds, else NR if φ3 holds, else none."""
        atoms, elapsed = self._solve(graph, costs or RegionCosts(), "next")
        best = any(name == "best" for name, _ in atoms["derived"])
        # best without phi2: the operator preferred a region farther off that no route reached (phi3
        # found nothing), so phi2's neighbour it is after all
        if "phi2" in atoms["flags"] or (best and "phi3" not in atoms["flags"]):
            formula = "phi2"
            chosen = next(args[0] for name, args in atoms["derived"] if name == "best")
            route = [r for r in (graph.robot_region, chosen) if r is not None]
        elif "phi3" in atoms["flags"]:
            formula, chosen = "phi3", atoms["goal"]
            route = _route(graph.robot_region, atoms["next"])
        else:
            formula, chosen, route = "none", None, []
        return self._decision(graph, formula, chosen, route, atoms, elapsed)

    def best_region_home(self, graph: SemanticGraph, costs: RegionCosts | None = None) -> Decision:
        """BestRgnHome: φ4, the cheapest chain of known regions from the robot's region home."""
        atoms, elapsed = self._solve(graph, costs or RegionCosts(), "home")
        chosen = atoms["goal"]
        route = _route(graph.robot_region, atoms["next"]) if chosen is not None else []
        return self._decision(graph, "phi4", chosen, route, atoms, elapsed)

    NextBestRgn = next_best_region
    BestRgnHome = best_region_home

    def rejections(self, graph: SemanticGraph, costs: RegionCosts | None = None) -> dict[str, list[Rejection]]:
        """What phi1 says of every region of `graph` now (with `costs`, none by default): region id ->
        its Rejections (empty for a candidate). Scoring reads infeasibility from here, as the drone's
        decisions do, rather than working it out again."""
        return self.next_best_region(graph, costs).rejections

    # -- internals -----------------------------------------------------------------------------------

    def program(self, graph: SemanticGraph, costs: RegionCosts, query: str) -> str:
        """The whole logic program for one decision: rules, operator rules and facts."""
        return "\n".join([self._base, *self._operator, graph_to_facts(graph), costs_to_facts(graph, costs),
                          f"query({query})."])

    def _solve(self, graph: SemanticGraph, costs: RegionCosts, query: str) -> tuple[dict[str, Any], float]:
        """Ground the rules on the facts, compute fMinNeigh / fMinCost for the goals the rules name,
        ground the route choice on them (the rules' ``routes`` part) and read the one answer.

        The rules come from their parsed form (parsed once, in :meth:`statements`); the facts come
        as tables through :class:`FactFeed` (facts.py: no text parse)."""
        if graph.robot_region is None:
            raise ValueError("the graph has no loc(rob, region): set_robot_location first")
        start = compute_time()
        ctl = clingo.Control(["--warn=none"])
        with ast.ProgramBuilder(ctl) as builder:
            for statement in self.statements():
                builder.add(statement)
        if costs.extra_facts:
            ctl.add("base", [], "\n".join(fact.strip() for fact in costs.extra_facts))
        edges = graph.edges()
        edge_cm = edge_costs_cm(graph, costs, edges)
        feed = FactFeed({**graph_rows(graph, edges), **cost_rows(graph, costs, edge_cm), "query/1": [query]})
        ctl.ground([("base", [])], context=feed)
        feed.rows = self._route_rows(ctl, graph, edges, edge_cm, query)
        ctl.ground([("routes", [])], context=feed)
        shown: list[str] = []
        with ctl.solve(yield_=True) as handle:
            for model in handle:
                shown = [symbol_text(symbol) for symbol in model.symbols(shown=True)]
                break
            else:  # only operator rules adding constraints can make the program unsatisfiable
                log.warning("the rules have no answer for this graph (query %s)", query)
        return read_atoms(shown), compute_time() - start

    def statements(self) -> list[ast.AST]:
        """rules.lp, the fact feeder and the operator rules, parsed (once per rule set)."""
        if self._parsed is None:
            parsed: list[ast.AST] = []
            for text in (self._base, FEEDER_RULES, *self._operator):
                ast.parse_string(text, parsed.append)  # each text starts with its own `#program base.`
            self._parsed = parsed
        return self._parsed

    @staticmethod
    def _route_rows(ctl: clingo.Control, graph: SemanticGraph, edges: list[tuple[str, str]],
                    edge_cm: dict[tuple[str, str], int], query: str) -> FactRows:
        """route_cost/2 and route_parent/2 rows for the rules' goals (target/1 or home/1), over the
        regions the rules allow on a route (trav/1)."""
        def names(name: str) -> list[str]:
            cut = len(name) + 1  # "trav(rgn7)" -> "rgn7": one conversion per atom
            return [symbol_text(a.symbol)[cut:-1] for a in ctl.symbolic_atoms.by_signature(name, 1)]

        allowed = set(names("trav"))
        if not allowed:
            return {}
        goals = names("target") if query == "next" else [h for h in names("home") if h in allowed]
        adjacency: dict[str, list[str]] = {}
        for a, b in edges:
            adjacency.setdefault(a, []).append(b)
            adjacency.setdefault(b, []).append(a)
        assert graph.robot_region is not None
        route_costs, tree = route_tree(graph.robot_region, allowed, goals, lambda r: adjacency.get(r, []),
                                       lambda a, b: edge_cm[(a, b) if a < b else (b, a)])
        return {"route_cost/2": [f"{goal},{cm}" for goal, cm in route_costs.items()],
                "route_parent/2": [f"{region},{before}" for region, before in tree.items()]}

    def _decision(self, graph: SemanticGraph, formula: str, chosen: str | None, route: list[str],
                  atoms: dict[str, Any], elapsed: float) -> Decision:
        cost_cm = None if formula == "none" or chosen is None else atoms["chosen_cost"]
        explanation: dict[str, list[str]] = {r: [] for r in graph.regions}
        for region_id, text in atoms["explaining"]:
            explanation.setdefault(region_id, []).append(text)
        if formula == "phi4" and chosen is None:
            home = graph.home_region
            if home is not None:
                explanation.setdefault(home, []).append(f"no_way_home({home})")
        for region_id in route:
            if region_id != chosen:
                explanation[region_id].append(f"on_route({region_id})")
        explanation = {r: sorted(v) for r, v in explanation.items()}
        decision = Decision(formula=formula, chosen=chosen, route=route,
                            cost_m=None if cost_cm is None else cost_cm / 100.0,
                            explanation=explanation, rejections=parse_rejections(explanation),
                            derived=sorted(atoms["derived"]), solve_time_s=elapsed)
        log.debug("decision %s -> %s route %s in %.2f ms", formula, chosen, route, elapsed * 1e3)
        return decision


def read_atoms(shown: list[str]) -> dict[str, Any]:
    """Sort the model's shown atoms (as text) into what the Decision needs. Only the first argument
    of an explaining atom is split off (the rest stays the rules' text); the derived links and
    route_next/2 have constant arguments."""
    out: dict[str, Any] = {"flags": set(), "derived": [], "explaining": [], "next": {}, "goal": None,
                           "chosen_cost": None}
    for text in shown:
        paren = text.find("(")
        if paren < 0:
            out["flags"].add(text)
            continue
        name = text[:paren]
        if name in _EXPLAINING:
            comma = text.find(",", paren)
            out["explaining"].append((text[paren + 1:comma], text))
            if name == "chosen" and text.startswith("cost(", comma + 1):
                out["chosen_cost"] = int(text[comma + 6:-2])
        elif name in _DERIVED:
            out["derived"].append((name, tuple(text[paren + 1:-1].split(","))))
        elif name == "route_next":
            first, second = text[paren + 1:-1].split(",")
            out["next"][first] = second
        elif name == "goal":
            out["goal"] = text[paren + 1:-1]
    return out


def _route(start: str | None, next_of: dict[str, str]) -> list[str]:
    """Follow the rules' route_next/2 chain from the robot's region (a simple path)."""
    route = [start] if start is not None else []
    while route and route[-1] in next_of and len(route) <= len(next_of) + 1:
        route.append(next_of[route[-1]])
    return route


def _check_program(texts: list[str], source: str) -> None:
    """Parse and ground `texts` (the last one is the one being checked) on no facts; raise RuleError
    with clingo's first error message about the last text. The rules are ASCII: clingo cuts long
    messages at a byte count, and a message cut inside a multi-byte character aborts the process."""
    for number, row in enumerate(texts[-1].splitlines(), start=1):
        odd = next((c for c in row if not c.isascii()), None)
        if odd is not None:
            raise RuleError(f"{source}:{number}: character {odd!r} is not ASCII (the rules are ASCII)", number, source)
    messages: list[str] = []

    def on_message(code: clingo.MessageCode, message: str) -> None:
        messages.append(message)

    ctl = clingo.Control(["--warn=none"], logger=on_message, message_limit=5)
    try:
        for text in texts[:-1]:
            ctl.add("base", [], text)
        messages.clear()
        ctl.add("base", [], texts[-1])
        ctl.ground([("base", [])])
    except RuntimeError as exc:
        first = next((m for m in messages if "error" in m), messages[0] if messages else str(exc))
        match = _LOCATION_RE.search(first)
        line = int(match.group(1)) if match else None
        text = _LOCATION_RE.sub(lambda m: f"{source}:{m.group(1)}:{m.group(2)}", first).strip()
        raise RuleError(text, line, source) from None
