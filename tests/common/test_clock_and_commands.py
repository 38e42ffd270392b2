"""The mission clock charges thought by kind (fixed or measured), and the operator's commands reach the
mission at step boundaries."""

from __future__ import annotations

import pytest

from explorer.common.clock import ComputeKind, MissionClock
from explorer.common.commands import MissionStop, OperatorCommands, StopKind
from explorer.common.results import EndReason


def test_measured_thought_hovers_for_the_compute_and_is_counted_by_kind():
    clock = MissionClock()
    assert clock.think(ComputeKind.PLANNING, 0.25) == 0.25
    clock.spent(ComputeKind.FRONTIERS, 0.1)  # while flying: counted, not hovered
    assert clock.compute_s[ComputeKind.PLANNING] == 0.25 and clock.compute_s[ComputeKind.FRONTIERS] == 0.1
    assert clock.thought_s[ComputeKind.FRONTIERS] == 0.0 and not clock.deterministic


def test_fixed_thought_hovers_the_same_whatever_the_compute():
    clock = MissionClock(think_time_s=0.05)
    assert clock.think(ComputeKind.REASONING, 3.0) == 0.05
    assert clock.think(ComputeKind.REASONING, 0.0) == 0.05
    assert clock.thought_s[ComputeKind.REASONING] == pytest.approx(0.1)
    assert clock.compute_s[ComputeKind.REASONING] == 3.0 and clock.deterministic


def test_commands_stop_the_mission_at_the_next_step_boundary():
    commands = OperatorCommands(max_steps=2)
    commands.checkpoint()
    commands.recall.set()
    assert commands.stop_flying()
    with pytest.raises(MissionStop) as stop:
        commands.checkpoint()
    assert stop.value.kind is StopKind.RECALL
    commands.returning = True  # on the way home a recall has nothing more to say
    assert not commands.stop_flying()
    commands.checkpoint()
    with pytest.raises(MissionStop) as stop:
        commands.checkpoint()
    assert stop.value.kind is StopKind.STEP_LIMIT
    commands.abort.set()
    with pytest.raises(MissionStop) as stop:
        commands.checkpoint()
    assert stop.value.kind is StopKind.ABORT


def test_an_end_reason_says_when_the_drone_did_not_come_home():
    assert EndReason.BUDGET.label(returned_home=True) == "budget"
    assert EndReason.EXPLORED.label(returned_home=False) == "explored_not_home"
    assert EndReason.ABORTED.label(returned_home=False) == "aborted"
