"""The high-level reasoner of section VII: NextBestRgn (φ2, else φ3) and BestRgnHome (φ4).

The logic lives in ``rules.lp`` (φ1-φ4 and the explanations); this module only hands clingo the
graph and the costs as facts, solves, and reads the answer back as a :class:`Decision`. Every
decision grounds the rules afresh with a new ``clingo.Control`` (measured in
benchmarks/bench_reasoner.py: a few milliseconds for 200 regions, so no multi-shot bookkeeping).

Operator rules are added with :meth:`Reasoner.add_rules`. They are clingo rules read after rules.lp
and may use its extension points (``avoid(R, Why)``, ``avoid_route(R, Why)``, ``penalty(R, C)``) and
the mission's facts (``battery_pct(N)``, the graph predicates). A rule file that clingo refuses
raises :class:`RuleError` with clingo's message and line; the reasoner keeps the rules it had.
See ``examples/avoid_dust_low_battery.lp``.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import clingo

from explorer.knowledge.costs import RegionCosts
from explorer.knowledge.explain import region_sentences
from explorer.knowledge.semantic_graph import SemanticGraph
from explorer.log import get_logger

log = get_logger(__name__)

RULES_PATH = Path(__file__).with_name("rules.lp")
_LOCATION_RE = re.compile(r"<string>:(\d+):(\d+)")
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


@dataclass
class Decision:
    """What the reasoner concluded.

    `formula`: "phi2" | "phi3" | "none" (NextBestRgn) or "phi4" (BestRgnHome); `chosen`: the region to
    explore next (or home for φ4), None when nothing holds; `route`: region ids from the robot's
    region to `chosen` (empty when none); `cost_m`: the rules' cost of the choice, metres.
    `explanation`: region id -> the rules' atoms about it, e.g. ``rejected(rgn5,gas(flammable))``,
    ``chosen(rgn7,cost(1234))`` (cm); `sentences`: region id -> one readable sentence;
    `derived`: the succ/best/bestNeigh/bestHome links as (predicate, args).
    """

    formula: str
    chosen: str | None
    route: list[str] = field(default_factory=list)
    cost_m: float | None = None
    explanation: dict[str, list[str]] = field(default_factory=dict)
    derived: list[tuple[str, tuple[str, ...]]] = field(default_factory=list)
    solve_time_s: float = 0.0
    _sentences: dict[str, str] | None = field(default=None, repr=False, compare=False)

    @property
    def sentences(self) -> dict[str, str]:
        """Region id -> one readable sentence (phrased on first use: the mission loop rarely needs them)."""
        if self._sentences is None:
            self._sentences = region_sentences(self)
        return self._sentences

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the `explanation` of a DecisionEvent)."""
        return {"formula": self.formula, "chosen": self.chosen, "route": list(self.route),
                "cost_m": self.cost_m, "solve_time_s": self.solve_time_s,
                "regions": {r: {"reasons": self.explanation.get(r, []), "sentence": self.sentences.get(r, "")}
                            for r in sorted(set(self.explanation) | set(self.sentences))},
                "derived": [f"{name}({','.join(args)})" for name, args in self.derived]}


class Reasoner:
    """Runs rules.lp (or `rules_path`) plus operator rules on a graph and its costs."""

    def __init__(self, rules_path: str | Path | None = None, extra_rules: list[str] | tuple[str, ...] = ()) -> None:
        path = Path(rules_path) if rules_path is not None else RULES_PATH
        self.rules_path = path
        self._base = path.read_text()
        self._operator: list[str] = []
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
        log.info("operator rules added from %s (%d rule texts now)", source, len(self._operator))

    def clear_rules(self) -> None:
        """Drop every operator rule (back to rules.lp alone)."""
        self._operator.clear()

    # -- Algorithm 3 ---------------------------------------------------------------------------------

    def next_best_region(self, graph: SemanticGraph, costs: RegionCosts | None = None) -> Decision:
        """NextBestRgn: BR if φ2 holds, else NR if φ3 holds, else none."""
        atoms, elapsed = self._solve(graph, costs or RegionCosts(), "next")
        if "phi2" in atoms["flags"]:
            formula = "phi2"
            chosen = next(args[0] for name, args in atoms["derived"] if name == "best")
            route = [graph.robot_region, chosen]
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

    # -- internals -----------------------------------------------------------------------------------

    def program(self, graph: SemanticGraph, costs: RegionCosts, query: str) -> str:
        """The whole logic program for one decision: rules, operator rules and facts."""
        return "\n".join([self._base, *self._operator, graph.to_facts(), costs.to_facts(graph),
                          f"query({query})."])

    def _solve(self, graph: SemanticGraph, costs: RegionCosts, query: str) -> tuple[dict[str, Any], float]:
        if graph.robot_region is None:
            raise ValueError("the graph has no loc(rob, region): set_robot_location first")
        start = time.perf_counter()
        ctl = clingo.Control(["--warn=none"])
        ctl.add("base", [], self._base)
        for text in self._operator:
            ctl.add("base", [], text)
        ctl.add("base", [], graph.to_facts() + costs.to_facts(graph) + f"query({query}).\n")
        ctl.ground([("base", [])])
        symbols, model_cost = _optimal_model(ctl)
        elapsed = time.perf_counter() - start
        if symbols is None:  # only operator rules adding constraints can make the program unsatisfiable
            log.warning("the rules have no answer for this graph (query %s)", query)
            symbols = []
        atoms = _read_atoms(symbols)
        # The route cost is the optimum of the rules' #minimize (0 when the route has no step).
        atoms["route_cost"] = (model_cost[0] if model_cost else 0) if atoms["goal"] is not None else None
        atoms["explaining"] = [(r, f"chosen({r},cost({atoms['route_cost']}))" if "cheapest_route" in text else text)
                               for r, text in atoms["explaining"]]
        return atoms, elapsed

    def _decision(self, graph: SemanticGraph, formula: str, chosen: str | None, route: list[str],
                  atoms: dict[str, Any], elapsed: float) -> Decision:
        cost_cm = atoms["route_cost"] if formula != "phi2" else atoms["chosen_cost"]
        if formula == "none" or chosen is None:
            cost_cm = None
        explanation = {r: [] for r in graph.regions}
        for region_id, text in atoms["explaining"]:
            explanation.setdefault(region_id, []).append(text)
        if formula == "phi4" and chosen is None:
            home = graph.home_region
            if home is not None:
                explanation.setdefault(home, []).append(f"no_way_home({home})")
        for region_id in route:
            if region_id != chosen:
                explanation[region_id].append(f"on_route({region_id})")
        decision = Decision(formula=formula, chosen=chosen, route=route,
                            cost_m=None if cost_cm is None else cost_cm / 100.0,
                            explanation={r: sorted(v) for r, v in explanation.items()},
                            derived=sorted(atoms["derived"]), solve_time_s=elapsed)
        log.debug("decision %s -> %s route %s in %.2f ms", formula, chosen, route, elapsed * 1e3)
        return decision


def _optimal_model(ctl: clingo.Control) -> tuple[list[clingo.Symbol] | None, list[int]]:
    """Shown atoms and cost of an optimal model. Reading a model's atoms into Python costs more than
    finding it, so the first pass reads only the first model's atoms and the later models' costs; when
    the optimum came later, a second pass asks for one model at the optimum (opt-mode enum,bound)."""
    first: list[clingo.Symbol] | None = None
    cost: list[int] = []
    count = 0
    with ctl.solve(yield_=True) as handle:
        for model in handle:
            if count == 0:
                first = model.symbols(shown=True)
            count += 1
            cost = list(model.cost)
    if count <= 1:
        return first, cost
    ctl.configuration.solve.opt_mode = "enum," + ",".join(str(c) for c in cost)  # type: ignore[union-attr]
    ctl.configuration.solve.models = 1  # type: ignore[union-attr]
    with ctl.solve(yield_=True) as handle:
        for model in handle:
            return model.symbols(shown=True), list(model.cost)
    return first, cost


def _read_atoms(symbols: list[clingo.Symbol]) -> dict[str, Any]:
    out: dict[str, Any] = {"flags": set(), "derived": [], "explaining": [], "next": {}, "goal": None,
                           "route_cost": None, "chosen_cost": None}
    for sym in symbols:
        name, args = sym.name, sym.arguments
        if not args:
            out["flags"].add(name)
        elif name in _DERIVED:
            out["derived"].append((name, tuple(str(a) for a in args)))
        elif name in _EXPLAINING:
            out["explaining"].append((str(args[0]), str(sym)))
            if name == "chosen" and args[1].name == "cost":
                out["chosen_cost"] = args[1].arguments[0].number
        elif name == "next":
            out["next"][str(args[0])] = str(args[1])
        elif name == "goal":
            out["goal"] = str(args[0])
    return out


def _route(start: str | None, next_of: dict[str, str]) -> list[str]:
    """Follow the next/2 chain from the robot's region (the rules guarantee it is a simple path)."""
    route = [start] if start is not None else []
    while route and route[-1] in next_of and len(route) <= len(next_of) + 1:
        route.append(next_of[route[-1]])
    return route


def _check_program(texts: list[str], source: str) -> None:
    """Parse and ground `texts` (the last one is the one being checked) on no facts; raise RuleError
    with clingo's first error message about the last text."""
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
