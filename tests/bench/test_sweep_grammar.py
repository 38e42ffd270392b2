"""The sweep grammar: what each option accepts, and the one-line error for what it refuses."""

from __future__ import annotations

import pytest

from explorer.bench.sweep import (
    PROBLEMS,
    MissionJob,
    SweepSpec,
    check_size,
    parse_budgets,
    parse_scenes,
    parse_seeds,
    parse_strategies,
    sweep_from_args,
)
from explorer.errors import UserError
from explorer.mission.config import STRATEGIES


def test_seeds_are_ranges_lists_or_a_count() -> None:
    assert parse_seeds("0-19") == list(range(20))
    assert parse_seeds("3,5,9") == [3, 5, 9]
    assert parse_seeds("0-2,10,1") == [0, 1, 2, 10]
    assert parse_seeds("4") == [0, 1, 2, 3]  # a count, as `--seeds 10` always meant
    assert parse_seeds("7-7") == [7]


@pytest.mark.parametrize("text", ["", "a", "5-2", "-3", "0-x", "0"])
def test_bad_seeds_name_the_option(text: str) -> None:
    with pytest.raises(UserError, match=r"^--seeds: "):
        parse_seeds(text)


def test_budgets_are_none_fractions_of_the_oracle_or_seconds() -> None:
    budgets = parse_budgets("none,0.4,0.60,300s,0.4")
    assert [(b.text, b.kind, b.value) for b in budgets] == [
        ("none", "none", None), ("0.4", "fraction", 0.4), ("0.6", "fraction", 0.6), ("300s", "seconds", 300.0)]


@pytest.mark.parametrize("text", ["", "cheap", "0", "-0.5", "11", "0s", "nan", "inf"])
def test_bad_budgets_name_the_option_and_what_is_allowed(text: str) -> None:
    with pytest.raises(UserError, match=r"^--budgets: .*"):
        parse_budgets(text)


def test_strategies_all_is_the_registry() -> None:
    assert parse_strategies("all") == list(STRATEGIES)
    assert parse_strategies("frontier,semantic,frontier") == ["frontier", "semantic"]
    with pytest.raises(UserError, match=r"^--strategies: unknown strategy 'greedy'; expected all or some of semantic"):
        parse_strategies("frontier,greedy")


def test_scenes_expand_corpus_globs_and_check_names() -> None:
    names = parse_scenes("mine,corpus:gen-small-*,gen:small:7")
    assert names[0] == "mine" and names[-1] == "gen:small:7"
    assert names[1:-1] and all(n.startswith("corpus:gen-small-") for n in names[1:-1])
    with pytest.raises(UserError, match=r"^--scenes: unknown scene 'nowhere'; expected a bundled scene"):
        parse_scenes("mine,nowhere")
    with pytest.raises(UserError, match=r"^--scenes: 'corpus:zzz\*' matches no corpus scene"):
        parse_scenes("corpus:zzz*")
    with pytest.raises(UserError, match=r"^--scenes: 'gen:huge:1' is not a generated mine"):
        parse_scenes("gen:huge:1")


def test_without_scenes_the_sweep_is_the_problems_preset() -> None:
    spec = sweep_from_args("", "frontier", "none", "2", "")
    jobs = spec.missions()
    assert len(jobs) == len(PROBLEMS) * 2
    assert jobs[0] == MissionJob("mine", "frontier", "preset:problem-1", 0, "problem-1")
    assert {j.preset for j in jobs} == {p for _, p in PROBLEMS}
    assert len(sweep_from_args("", "all", "", "1", "problem-5").missions()) == len(STRATEGIES)


def test_a_sweep_is_the_product_of_its_axes() -> None:
    spec = sweep_from_args("mine,mine-loops", "all", "none,0.4,0.6,0.8", "0-19", "")
    jobs = spec.missions()
    assert len(jobs) == 2 * len(STRATEGIES) * 4 * 20 == len(set(jobs))
    assert jobs[0].label == "mine none"
    assert SweepSpec.from_dict(spec.to_dict()) == spec


def test_budgets_or_problems_with_the_wrong_form_are_refused() -> None:
    with pytest.raises(UserError, match=r"^--budgets: the Problems preset"):
        sweep_from_args("", "all", "0.4", "1", "")
    with pytest.raises(UserError, match=r"^--problems: "):
        sweep_from_args("mine", "all", "none", "1", "problem-1")
    with pytest.raises(UserError, match=r"^--problems: unknown problem 'problem-9'"):
        sweep_from_args("", "all", "", "1", "problem-9").missions()


def test_a_sweep_over_the_limit_is_refused_unless_asked() -> None:
    jobs = sweep_from_args("mine", "all", "none", "0-99", "").missions()
    with pytest.raises(UserError, match=r"^--max-missions: this sweep is 400 missions, more than the limit of 100"):
        check_size(jobs, 100)
    check_size(jobs, 400)
