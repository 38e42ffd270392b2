"""Replacing rules.lp in a Reasoner: clingo checks the text first; a refusal names the line and keeps
the rules in use; non-ASCII text is refused before clingo sees it (a message cut inside a multi-byte
character would abort the process)."""

from __future__ import annotations

import pytest

from explorer.knowledge import Reasoner
from explorer.knowledge.reasoner import RULES_PATH, RuleError


def test_a_refused_text_names_its_line_and_keeps_the_rules():
    reasoner = Reasoner()
    with pytest.raises(RuleError) as refused:
        reasoner.replace_rules("a(1).\nb(X) :- a(X.\n", source="rules")
    assert refused.value.line == 2 and "rules:2" in str(refused.value)
    assert reasoner.rules_text == RULES_PATH.read_text()


def test_non_ascii_rules_are_refused_with_their_line():
    reasoner = Reasoner()
    with pytest.raises(RuleError, match=r"rules:3: character 'é' is not ASCII") as refused:
        reasoner.replace_rules("a(1).\n% fine\nb(\"café\").\n", source="rules")
    assert refused.value.line == 3 and reasoner.rules_text == RULES_PATH.read_text()


def test_accepted_rules_are_used():
    reasoner = Reasoner()
    text = RULES_PATH.read_text() + "\n#program base.\n% an operator's copy\n"
    reasoner.replace_rules(text)
    assert reasoner.rules_text == text and reasoner.statements()
