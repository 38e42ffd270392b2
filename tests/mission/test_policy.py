"""Every tuned number is a field of a frozen policy in MissionConfig, listed in docs/parameters.md."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from explorer.cli import main
from explorer.mission import MissionConfig
from explorer.mission.policy import MissionPolicy, policy_markdown

DOC = Path(__file__).resolve().parents[2] / "docs" / "parameters.md"


def test_docs_parameters_is_what_explorer_params_prints(capsys):
    assert main(["params"]) == 0
    assert capsys.readouterr().out == DOC.read_text() == policy_markdown()


def test_the_json_listing_holds_every_policy_and_its_defaults(capsys):
    assert main(["params", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert set(listed) == {f.name for f in dataclasses.fields(MissionPolicy)}
    assert listed["navigation"]["reserve_s"] == MissionConfig().policy.navigation.reserve_s


def test_policies_are_frozen():
    policy = MissionPolicy()
    with pytest.raises(dataclasses.FrozenInstanceError):
        policy.explore.max_steps = 1  # type: ignore[misc]


def test_the_step_cap_grows_with_the_battery() -> None:
    explore = MissionPolicy().explore
    assert explore.step_cap(300.0) == explore.max_steps == 400  # a short mission keeps the floor
    assert explore.step_cap(3600.0) == 1800  # an hour's battery: a step every 2 s
