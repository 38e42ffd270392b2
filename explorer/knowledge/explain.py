"""One readable sentence per region from the rules' explanation atoms (for the console and the CLI).

The atoms are the rules' own words (``rejected(rgn5,gas(flammable))``); this module only phrases
them. Costs and widths in the atoms are centimetres.
"""

from __future__ import annotations

import clingo

_FORMULA_WORDS = {"phi2": "the nearest candidate next to the robot, less its frontier's worth (φ2)",
                  "phi3": "the cheapest route through explored regions (φ3)",
                  "phi4": "the cheapest way home (φ4)",
                  "tour": "the first region of the cheapest tour through every candidate (tour)"}

# avoid/2 reasons the mission itself adds (explorer.mission.network: left_reason, and
# beyond_battery(Need, Have) in centimetres); any other reason comes from an operator's rules
_AVOID_WORDS = {"hazard_sensed": "exploring it ended on a hazard sensed in it; it is not entered again",
                "hazard_beyond": "exploring it ended on a hazard since placed in a region of its own; "
                                 "no region is explored twice",
                "operator": "the operator drew a no-go box over it"}


def _avoid_words(why: clingo.Symbol) -> str:
    if why.name == "beyond_battery" and len(why.arguments) == 2:
        need, have = why.arguments
        return (f"out of the battery's reach: there and home is about {_m(need)}, the battery affords "
                f"{_m(have)} beyond the reserve")
    return _AVOID_WORDS.get(str(why), f"avoided by an operator rule ({why})")


def _m(cm: clingo.Symbol) -> str:
    return f"{cm.number / 100.0:.2f} m"


def _phrase(atom: clingo.Symbol, formula: str, chosen: str | None) -> str:
    kind, what = atom.name, atom.arguments[1] if len(atom.arguments) > 1 else None
    if kind == "on_route":
        return "on the route" if formula != "phi4" else "on the way home"
    if kind == "no_way_home":
        return "home, but no chain of known regions leads there"
    assert what is not None
    args = what.arguments
    phrases = {
        ("rejected", "explored"): lambda: "already explored",
        ("rejected", "vision"): lambda: ("vision not reported yet (unknown is not clear)"
                                         if args[0].name == "unknown" else f"vision is {args[0]} (needs clear)"),
        ("rejected", "gas"): lambda: ("gas not measured yet (unknown is not safe)" if args[0].name == "unknown"
                                      else "flammable gas reported" if args[0].name == "flammable"
                                      else f"gas is {args[0]}"),
        ("rejected", "too_narrow"): lambda: f"entrance {_m(args[0])} is not wider than the robot ({_m(args[1])})",
        ("rejected", "not_connected"): lambda: "not connected to any known region",
        ("rejected", "unreachable"): lambda: "no path through known free space",
        ("rejected", "avoid"): lambda: _avoid_words(args[0]),
        ("chosen", "cost"): lambda: f"chosen: {_FORMULA_WORDS.get(formula, 'chosen')}, cost {_m(args[0])}",
        ("beaten", "cost"): lambda: f"candidate, but its cost {_m(args[0])} (less its frontier's worth) is "
                                    f"higher than the chosen {chosen}'s",
        ("chosen", "worth"): lambda: f"its open frontier counts as {_m(args[0])} of flight",
        ("chosen", "preferred"): lambda: "the operator asked to explore it next",
        ("beaten", "worth"): lambda: f"its open frontier counts as {_m(args[0])} of flight",
        ("chosen", "tour_position"): lambda: "chosen: first of the tour through every candidate",
        ("chosen", "tour_cost"): lambda: f"the whole tour, then home, is about {_m(args[0])}",
        ("later", "tour_position"): lambda: f"candidate, visited later: place {args[0]} of the tour",
        ("dropped", "budget"): lambda: "candidate, but left out of the tour: the battery cannot take in all",
        ("beaten", "no_known_route"): lambda: "candidate, but no route through explored regions reaches it",
        ("deferred", "not_neighbour"): lambda: f"candidate, but not next to the robot's region {args[0]}; "
                                               f"φ2 looks at neighbours first",
    }
    phrase = phrases.get((kind, what.name))
    return phrase() if phrase else str(atom)


def region_sentences(formula: str, chosen: str | None, explanation: dict[str, list[str]],
                     derived: list[tuple[str, tuple[str, ...]]]) -> dict[str, str]:
    """Region id -> one sentence, e.g. ``"rgn5: not a candidate: flammable gas reported."``, from a
    decision's formula, chosen region, explanation atoms and derived links (see Decision)."""
    out: dict[str, str] = {}
    for region_id, atoms in explanation.items():
        parsed = [clingo.parse_term(text) for text in atoms]
        rejected = [_phrase(a, formula, chosen) for a in parsed if a.name == "rejected"]
        others = [_phrase(a, formula, chosen) for a in parsed if a.name != "rejected"]
        parts = []
        if rejected:
            parts.append("not a candidate: " + "; ".join(rejected))
        parts += others
        if not parts:
            parts.append("candidate" if any(n == "succ" and a[0] == region_id for n, a in derived)
                         else "not involved in this decision")
        out[region_id] = f"{region_id}: " + "; ".join(parts) + "."
    return out
