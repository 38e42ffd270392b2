"""What the reasoner concluded (`Decision`), with the rules' rejections typed (`Rejection`): parsed once,
where the reasoner reads the model, so that no caller reads clingo atoms as text."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import clingo

from explorer.knowledge.explain import region_sentences


class RejectReason(StrEnum):
    """Why phi1 rejects a region: one value per failed condition (the rules' rejected/2 atoms)."""

    EXPLORED = "explored"
    VISION = "vision"
    GAS = "gas"
    TOO_NARROW = "too_narrow"
    NOT_CONNECTED = "not_connected"
    UNREACHABLE = "unreachable"
    AVOID = "avoid"


@dataclass(frozen=True)
class Rejection:
    """One rejected(R, Why) atom: `region`, `reason`, and Why's arguments (`value`: the vision or gas
    value, the avoid reason; `numbers`: too_narrow's widths in cm, beyond_battery's metres in cm)."""

    region: str
    reason: RejectReason
    value: str = ""
    numbers: tuple[int, ...] = ()

    @classmethod
    def from_symbol(cls, atom: clingo.Symbol) -> Rejection:
        region, why = atom.arguments
        reason = RejectReason(why.name)
        args = why.arguments
        if reason is RejectReason.AVOID and args:
            inner = args[0]
            numbers = tuple(a.number for a in inner.arguments if a.type is clingo.SymbolType.Number)
            return cls(str(region), reason, inner.name or str(inner), numbers)
        value = args[0].name if args and args[0].type is clingo.SymbolType.Function else ""
        numbers = tuple(a.number for a in args if a.type is clingo.SymbolType.Number)
        return cls(str(region), reason, value, numbers)

    @property
    def unknown_reading(self) -> bool:
        """Rejected only because a sensor has not read this value yet: worth a closer look."""
        return self.reason in (RejectReason.GAS, RejectReason.VISION) and self.value == "unknown"

    @property
    def infeasible(self) -> bool:
        """Rejected for what the region is: flammable gas, degraded vision, or too narrow to fly."""
        if self.reason is RejectReason.GAS:
            return self.value == "flammable"
        if self.reason is RejectReason.VISION:
            return self.value not in ("unknown", "clear")
        return self.reason is RejectReason.TOO_NARROW


def parse_rejections(explanation: dict[str, list[str]]) -> dict[str, list[Rejection]]:
    """Region id -> its Rejections, from the rules' explanation atoms."""
    return {rid: [Rejection.from_symbol(clingo.parse_term(a)) for a in atoms if a.startswith("rejected(")]
            for rid, atoms in explanation.items()}


@dataclass
class Decision:
    """What the reasoner concluded.

    `formula`: "phi2" | "phi3" | "none" (NextBestRgn) or "phi4" (BestRgnHome); `chosen`: the region to
    explore next (or home for phi4), None when nothing holds; `route`: region ids from the robot's
    region to `chosen` (empty when none); `cost_m`: the rules' cost of the choice, metres.
    `explanation`: region id -> the rules' atoms about it, e.g. ``rejected(rgn5,gas(flammable))``,
    ``chosen(rgn7,cost(1234))`` (cm); `rejections`: the rejected atoms of `explanation`, typed;
    `sentences`: region id -> one readable sentence; `derived`: the succ/best/bestNeigh/bestHome links
    as (predicate, args).
    """

    formula: str
    chosen: str | None
    route: list[str] = field(default_factory=list)
    cost_m: float | None = None
    explanation: dict[str, list[str]] = field(default_factory=dict)
    rejections: dict[str, list[Rejection]] = field(default_factory=dict)
    derived: list[tuple[str, tuple[str, ...]]] = field(default_factory=list)
    solve_time_s: float = 0.0
    _sentences: dict[str, str] | None = field(default=None, repr=False, compare=False)

    @property
    def sentences(self) -> dict[str, str]:
        """Region id -> one readable sentence (phrased on first use: the mission loop rarely needs them)."""
        if self._sentences is None:
            self._sentences = region_sentences(self.formula, self.chosen, self.explanation, self.derived)
        return self._sentences

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the `explanation` of a DecisionEvent)."""
        return {"formula": self.formula, "chosen": self.chosen, "route": list(self.route),
                "cost_m": self.cost_m, "solve_time_s": self.solve_time_s,
                "regions": {r: {"reasons": self.explanation.get(r, []), "sentence": self.sentences.get(r, "")}
                            for r in sorted(set(self.explanation) | set(self.sentences))},
                "derived": [f"{name}({','.join(args)})" for name, args in self.derived]}
