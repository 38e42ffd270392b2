"""The sweep grammar of `explorer bench`: which missions a sweep flies.

    --scenes mine,mine-loops,corpus:*,gen:small:7   scene names; `corpus:*` is every corpus scene (a
                                                    glob over the catalogue), `gen:SIZE:SEED` a
                                                    generated mine (as `explorer scene generate`)
    --strategies all | semantic,frontier            `all` is every registered strategy
    --budgets none,0.4,0.6,0.8,300s                 `none`: the battery alone; a bare number: that
                                                    fraction of the scene's oracle tour time; `Ns`: N
                                                    simulated seconds
    --seeds 0-19 | 3,5,9 | 10                       a range or a list of seeds; a bare count N is
                                                    seeds 0 to N-1 (as before the grammar)

Without --scenes, a sweep is the paper's preset: Problems 1-5 (Table I), each flown with its scene's
budget. Every mission is a `MissionJob`; a sweep bigger than `max_missions` is refused unless asked
for, because a typo in a range can mean days of flying.
"""

from __future__ import annotations

import fnmatch
import re
from dataclasses import dataclass

from explorer.errors import UserError
from explorer.mission.config import STRATEGIES

PROBLEMS: tuple[tuple[str, str], ...] = (
    ("mine", "problem-1"),
    ("mine", "problem-2"),
    ("mine", "problem-3"),
    ("mine", "problem-4"),
    ("mine-loops", "problem-5"),
)
DEFAULT_MAX_MISSIONS = 2000  # about a day on two cores at the median mission of the bundled scenes
MAX_SEED = 2**31 - 1
MAX_FRACTION = 10.0  # of the oracle's time: beyond it the battery ends every mission first
MAX_BUDGET_S = 86_400.0
_GEN = re.compile(r"^gen:(small|medium|large):(\d{1,9})$")
_SECONDS = re.compile(r"^(\d+(?:\.\d+)?)s$")


@dataclass(frozen=True, order=True)
class MissionJob:
    """One mission of a sweep. `scene`: as the user named it (`mine`, `corpus:gen-small-101`,
    `gen:small:7`); `budget`: the budget as written (`none`, `0.4`: of the oracle's time, `300s`,
    `preset:problem-2`: the scene's preset); `preset`: the Problem this mission is, or None."""

    scene: str
    strategy: str
    budget: str
    seed: int
    preset: str | None = None

    @property
    def label(self) -> str:
        """What Table I calls this mission's row: its Problem, else scene and budget."""
        return self.preset or f"{self.scene} {self.budget}"


@dataclass(frozen=True)
class Budget:
    """A parsed budget: `kind` "none", "fraction" (of the oracle's time), "seconds" or "preset"."""

    text: str
    kind: str
    value: float | None = None


def parse_budget(text: str) -> Budget:
    text = text.strip()
    if text == "none":
        return Budget("none", "none")
    if text.startswith("preset:") and len(text) > len("preset:"):
        return Budget(text, "preset")
    seconds = _SECONDS.match(text)
    if seconds:
        value = float(seconds.group(1))
        if not 0 < value <= MAX_BUDGET_S:
            raise UserError(f"--budgets: {text!r} must be above 0 s and at most {MAX_BUDGET_S:g} s")
        return Budget(f"{value:g}s", "seconds", value)
    try:
        value = float(text)
    except ValueError:
        raise UserError(f"--budgets: {text[:40]!r} is not a budget; expected none, a fraction of the oracle's "
                        "time (0.4) or seconds (300s), comma-separated") from None
    if not 0 < value <= MAX_FRACTION:
        raise UserError(f"--budgets: {text!r} must be a fraction of the oracle's time above 0 and at most "
                        f"{MAX_FRACTION:g}")
    return Budget(f"{value:g}", "fraction", value)


def parse_budgets(text: str) -> list[Budget]:
    items = [t for t in text.split(",") if t.strip()]
    if not items:
        raise UserError("--budgets: empty; expected none, fractions of the oracle's time (0.4) or seconds (300s)")
    return list({b.text: b for b in map(parse_budget, items)}.values())


def parse_strategies(text: str) -> list[str]:
    if text.strip() == "all":
        return list(STRATEGIES)
    strategies = [s.strip() for s in text.split(",") if s.strip()]
    if not strategies:
        raise UserError(f"--strategies: empty; expected all or some of {', '.join(STRATEGIES)}")
    for s in strategies:
        if s not in STRATEGIES:
            raise UserError(f"--strategies: unknown strategy {s[:40]!r}; expected all or some of "
                            f"{', '.join(STRATEGIES)}")
    return list(dict.fromkeys(strategies))


def parse_seeds(text: str) -> list[int]:
    """`0-19`, `3,5,9`, `0-4,10`; a bare integer N is the count 0..N-1."""
    text = text.strip()
    if re.fullmatch(r"\d{1,9}", text):
        count = int(text)
        if not 1 <= count <= 100_000:
            raise UserError(f"--seeds: a bare number is a count of seeds, from 1 to 100000, got {text} "
                            "(seed 0 alone: 0-0)")
        return list(range(count))
    seeds: list[int] = []
    for part in text.split(","):
        m = re.fullmatch(r"(\d{1,10})(?:-(\d{1,10}))?", part.strip())
        if not m:
            raise UserError(f"--seeds: {part[:40]!r} is not a seed; expected a range (0-19), a list (3,5,9) or a "
                            "count (10)")
        low = int(m.group(1))
        high = int(m.group(2)) if m.group(2) is not None else low
        if high < low or high > MAX_SEED:
            raise UserError(f"--seeds: {part!r} must run upwards, from 0 to at most {MAX_SEED}")
        if high - low >= 1_000_000:
            raise UserError(f"--seeds: {part!r} holds more than 1000000 seeds")
        seeds.extend(range(low, high + 1))
    return list(dict.fromkeys(seeds))


def parse_scenes(text: str) -> list[str]:
    """Scene names, `corpus:*`-style globs expanded over the corpus catalogue (in catalogue order)."""
    from explorer.scene import list_scenes
    from explorer.scene.corpus import CORPUS_PREFIX, load_catalogue

    names: list[str] = []
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        if item.startswith(CORPUS_PREFIX):
            pattern = item[len(CORPUS_PREFIX):]
            catalogue = list(load_catalogue())
            matched = [n for n in catalogue if fnmatch.fnmatchcase(n, pattern)]
            if not matched:
                raise UserError(f"--scenes: {item[:60]!r} matches no corpus scene; the catalogue has "
                                f"{', '.join(catalogue[:12])}{' ...' if len(catalogue) > 12 else ''}")
            names += [CORPUS_PREFIX + n for n in matched]
        elif item.startswith("gen:"):
            if not _GEN.match(item):
                raise UserError(f"--scenes: {item[:60]!r} is not a generated mine; expected gen:SIZE:SEED with SIZE "
                                "small, medium or large")
            names.append(item)
        elif item in list_scenes():
            names.append(item)
        else:
            raise UserError(f"--scenes: unknown scene {item[:60]!r}; expected a bundled scene "
                            f"({', '.join(list_scenes())}), corpus:NAME or corpus:GLOB, or gen:SIZE:SEED")
    if not names:
        raise UserError("--scenes: empty; expected comma-separated scene names")
    return list(dict.fromkeys(names))


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep flies, as given on the command line (kept in the store so `--resume` can go on).
    `scenes` empty: the Problems preset (`problems` selects some of them, empty: all five)."""

    strategies: tuple[str, ...] = STRATEGIES
    seeds: tuple[int, ...] = (0,)
    scenes: tuple[str, ...] = ()
    budgets: tuple[str, ...] = ("none",)
    problems: tuple[str, ...] = ()

    def missions(self) -> list[MissionJob]:
        if not self.scenes:
            known = [p for _, p in PROBLEMS]
            for p in self.problems:
                if p not in known:
                    raise UserError(f"--problems: unknown problem {p[:40]!r}; expected some of {', '.join(known)}")
            chosen = [p for p in PROBLEMS if not self.problems or p[1] in self.problems]
            return [MissionJob(scene, strategy, f"preset:{preset}", seed, preset) for scene, preset in chosen
                    for strategy in self.strategies for seed in self.seeds]
        return [MissionJob(scene, strategy, budget, seed) for scene in self.scenes for budget in self.budgets
                for strategy in self.strategies for seed in self.seeds]

    def to_dict(self) -> dict:
        return {"strategies": list(self.strategies), "seeds": list(self.seeds), "scenes": list(self.scenes),
                "budgets": list(self.budgets), "problems": list(self.problems)}

    @classmethod
    def from_dict(cls, data: dict) -> SweepSpec:
        return cls(strategies=tuple(data["strategies"]), seeds=tuple(int(s) for s in data["seeds"]),
                   scenes=tuple(data["scenes"]), budgets=tuple(data["budgets"]), problems=tuple(data["problems"]))


def sweep_from_args(scenes: str, strategies: str, budgets: str, seeds: str, problems: str) -> SweepSpec:
    """The SweepSpec of the command line's strings; a bad one is a UserError naming the option."""
    if not scenes and budgets.strip() not in ("", "none"):
        raise UserError("--budgets: the Problems preset flies each problem's own budget; give --scenes to sweep "
                        "budgets")
    if scenes and problems:
        raise UserError("--problems: selects among Problems 1-5, which fly without --scenes; give one or the other")
    return SweepSpec(strategies=tuple(parse_strategies(strategies)), seeds=tuple(parse_seeds(seeds)),
                     scenes=tuple(parse_scenes(scenes)) if scenes else (),
                     budgets=tuple(b.text for b in parse_budgets(budgets or "none")),
                     problems=tuple(p.strip() for p in problems.split(",") if p.strip()))


def check_size(jobs: list[MissionJob], max_missions: int) -> None:
    """Refuse a sweep of more than `max_missions` missions (the user raises it with --max-missions)."""
    if len(jobs) > max_missions:
        raise UserError(f"--max-missions: this sweep is {len(jobs)} missions, more than the limit of {max_missions}; "
                        "narrow it or pass --max-missions N")
