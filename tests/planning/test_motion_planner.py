"""MotionPlanner: OMPL paths on real maps of tunnel scenes are collision-free against the true walls;
typed failures; planner registry."""

from __future__ import annotations

import numpy as np
import pytest
from plan_fixtures import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    GridMap,
    corridor_scene,
    map_scene,
    mesh_distance,
    tjunction_scene,
)

from explorer.errors import UnknownNameError
from explorer.planning import PLANNERS, MotionPlanner, PlanStatus, densify, path_length, planner_class

RADIUS = 0.3


@pytest.fixture(scope="module")
def corridor():
    scene = corridor_scene()
    vmap, _ = map_scene(scene, [(1, 1, 1.2), (6, 1, 1.2), (11, 1, 1.2), (11, 5, 1.2), (11, 9, 1.2)])
    return scene, vmap


@pytest.fixture(scope="module")
def tjunction():
    scene = tjunction_scene()
    vmap, _ = map_scene(scene, [(10, 9.5, 1.2), (10, 8.3, 1.2), (10, 10.3, 1.2), (10, 5, 1.2), (10, 1.2, 1.2),
                                (3, 1.2, 1.2), (17, 1.2, 1.2), (1, 1.2, 1.2), (19, 1.2, 1.2)])
    return scene, vmap


def _assert_safe(scene, vmap, planner, path, start, goal):
    assert np.allclose(path[0], start) and np.allclose(path[-1], goal)
    # valid in the map at the planner's check step (a quarter voxel) ...
    assert planner.is_valid(densify(path, 0.25 * vmap.resolution_m)).all(), "path leaves the valid space"
    # ... and, sampled every 2 cm, never closer to a true wall than the robot radius
    assert mesh_distance(scene, densify(path, 0.02)).min() >= RADIUS, "path too close to a wall"


@pytest.mark.parametrize("goal", [(11.0, 9.0, 1.2), (11.0, 4.0, 0.8)])
def test_corridor_path_turns_the_corner_collision_free(corridor, goal):
    scene, vmap = corridor
    planner = MotionPlanner(vmap, RADIUS)
    start, goal = np.array([1.0, 1.0, 1.2]), np.array(goal)
    result = planner.plan(start, goal)
    assert result.status is PlanStatus.EXACT, result.message
    _assert_safe(scene, vmap, planner, result.path, start, goal)
    # the corner forces a detour: longer than the straight line, not absurdly so
    assert np.linalg.norm(goal - start) < result.length_m < 1.5 * (10 + abs(goal[1] - 1) + 1)
    assert result.length_m == pytest.approx(path_length(result.path))


@pytest.mark.parametrize("goal", [(1.5, 1.2, 1.2), (18.5, 1.2, 1.5)])
def test_tjunction_paths_collision_free(tjunction, goal):
    scene, vmap = tjunction
    planner = MotionPlanner(vmap, RADIUS)
    start, goal = np.array([10.0, 9.5, 1.2]), np.array(goal)
    result = planner.plan(start, goal)
    assert result.status is PlanStatus.EXACT, result.message
    _assert_safe(scene, vmap, planner, result.path, start, goal)


def test_unknown_planner_name_lists_known_names(corridor):
    with pytest.raises(UnknownNameError) as err:
        MotionPlanner(corridor[1], RADIUS, planner="RRTfast")
    assert "RRTConnect" in str(err.value) and "RRTfast" in str(err.value)
    with pytest.raises(UnknownNameError):
        planner_class("nope")


@pytest.mark.parametrize("name", ["RRTConnect", "RRTstar", "PRM", "BITstar", "KPIECE1", "FMT"])
def test_registered_planners_solve_the_corridor(corridor, name):
    assert name in PLANNERS
    scene, vmap = corridor
    planner = MotionPlanner(vmap, RADIUS, planner=name, time_limit_s=0.3)
    start, goal = np.array([1.0, 1.0, 1.2]), np.array([11.0, 8.0, 1.2])
    result = planner.plan(start, goal)
    assert result.status is PlanStatus.EXACT, f"{name}: {result.message}"
    _assert_safe(scene, vmap, planner, result.path, start, goal)


def test_typed_failures(corridor):
    _, vmap = corridor
    planner = MotionPlanner(vmap, RADIUS)
    ok = np.array([1.0, 1.0, 1.2])
    assert planner.plan(np.array([1.0, 0.1, 1.2]), ok).status is PlanStatus.INVALID_START  # at a wall
    assert planner.plan(ok, np.array([11.0, 30.0, 1.2])).status is PlanStatus.INVALID_GOAL  # out of bounds
    assert planner.plan(ok, np.array([5.0, 1.0, 5.0])).status is PlanStatus.INVALID_GOAL  # above the roof


def test_empty_map_gives_invalid_start():
    planner = MotionPlanner(GridMap(np.zeros((20, 20, 10), np.int8)), RADIUS)
    result = planner.plan(np.array([1.0, 1.0, 1.0]), np.array([3.0, 3.0, 1.0]))
    assert result.status is PlanStatus.INVALID_START and result.path.shape == (0, 3)


def test_disconnected_goal_times_out_without_exception():
    g = np.full((40, 20, 10), OCCUPIED, np.int8)
    g[1:15, 1:-1, 1:-1] = FREE
    g[25:39, 1:-1, 1:-1] = FREE
    g[15:25, :, :] = UNKNOWN
    planner = MotionPlanner(GridMap(g), RADIUS, time_limit_s=0.05)
    result = planner.plan(np.array([1.5, 2.0, 1.0]), np.array([6.5, 2.0, 1.0]))
    assert result.status in (PlanStatus.TIMEOUT, PlanStatus.NOT_FOUND)
    assert "OMPL" in result.message and result.planning_time_s < 1.0
    assert planner.planner_calls == 1 and planner.validity_checks > 100


def test_validity_requirement_is_radius_margin_and_half_voxel(corridor):
    planner = MotionPlanner(corridor[1], 0.3, safety_margin_m=0.1)
    assert planner.validity.required_clearance_m == pytest.approx(0.3 + 0.1 + 0.1, abs=2e-3)


def test_query_k_gives_the_same_path_in_any_process_history(corridor):
    """OMPL's seed generator is process-wide: a planner's k-th query must not depend on what other
    planners (earlier missions in a server or a worker) asked before it."""
    _, vmap = corridor
    start, goal = np.array([1.0, 1.0, 1.2]), np.array([11.0, 9.0, 1.2])

    def two_paths(seed: int) -> list[np.ndarray]:
        planner = MotionPlanner(vmap, RADIUS, seed=seed)
        return [planner.plan(start, goal).path for _ in range(2)]

    first = two_paths(3)
    MotionPlanner(vmap, RADIUS, seed=9).plan(start, goal)  # other queries in between
    again = two_paths(3)
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert not np.array_equal(first[0], two_paths(4)[0])  # the seed matters


def _room_with_pillar() -> GridMap:
    """A 12 x 6 x 2.4 m room (0.2 m voxels) with a 2 m square pillar in its middle, all known."""
    g = np.full((62, 32, 14), OCCUPIED, np.int8)
    g[1:-1, 1:-1, 1:-1] = FREE
    g[26:36, 11:21, :] = OCCUPIED
    return GridMap(g)


def _roomy_planner(vmap, extra_m: float = 0.2, endpoint_m: float = 0.6) -> MotionPlanner:
    from explorer.planning import ValidityChecker

    planner = MotionPlanner(vmap, RADIUS, seed=1)
    hard = planner.validity
    roomy = ValidityChecker(vmap, RADIUS, hard.safety_margin_m + extra_m, hard.discretisation_allowance_m)
    planner.prefer_room(roomy, time_share=0.25, endpoint_m=endpoint_m)
    return planner


def test_roomy_planning_keeps_the_extra_clearance_away_from_the_ends():
    """Past the pillar the roomy try keeps 0.2 m more clearance than required wherever it is more
    than `endpoint_m` from the start and the goal; a plain planner's path grazes the pillar."""
    vmap = _room_with_pillar()
    start, goal = np.array([3.0, 3.2, 1.4]), np.array([9.4, 3.2, 1.4])
    planner = _roomy_planner(vmap)
    result = planner.plan(start, goal)
    assert result.ok and "roomy" in result.message
    assert (planner.roomy_paths, planner.tight_paths) == (1, 0)
    samples = densify(result.path, 0.05)
    away = np.all(np.abs(samples[:, None, :] - np.stack([start, goal])[None]).max(axis=2) > 0.6 + 0.2, axis=1)
    clearance = vmap.clearance_at(samples[away])
    assert clearance.min() >= planner.validity.required_clearance_m + 0.2 - 1e-3
    plain = MotionPlanner(vmap, RADIUS, seed=1).plan(start, goal)
    assert plain.ok and vmap.clearance_at(densify(plain.path, 0.05)).min() < clearance.min()


def test_roomy_planning_falls_back_to_the_required_clearance_in_a_tight_passage():
    """A slot wide enough for the required clearance and too narrow for the extra margin: the roomy try
    finds nothing within its share of the time, and the plan at the required clearance goes through."""
    g = np.full((62, 32, 14), OCCUPIED, np.int8)
    g[1:-1, 1:-1, 1:-1] = FREE
    g[30:32, :, :] = OCCUPIED  # a wall across the room ...
    g[30:32, 12:18, 4:10] = FREE  # ... with a 1.2 m square slot
    vmap = GridMap(g)
    planner = _roomy_planner(vmap)
    start, goal = np.array([3.0, 3.0, 1.4]), np.array([9.0, 3.0, 1.4])
    result = planner.plan(start, goal)
    assert result.ok and "roomy" not in result.message, result.message
    assert (planner.roomy_paths, planner.tight_paths) == (0, 1)
    assert planner.is_valid(densify(result.path, 0.05)).all()


def test_roomy_planning_starts_next_to_a_wall():
    """A drone stopped at the required clearance from a wall (invalid in the roomy space) still gets a
    roomy plan: the required clearance suffices around the start."""
    vmap = _room_with_pillar()
    planner = _roomy_planner(vmap)
    start = np.array([3.0, 0.2 + planner.validity.required_clearance_m + 0.05, 1.4])
    assert planner.is_valid(start[None])[0] and not planner.roomy.is_valid(start[None])[0]
    before = bytes(planner.roomy.snapshot().data)
    result = planner.plan(start, np.array([3.0, 4.0, 1.4]))
    assert result.ok and "roomy" in result.message
    assert bytes(planner.roomy.snapshot().data) == before  # the start's box is patched for the query only


def test_note_update_reaches_both_checkers(corridor):
    _, vmap = corridor
    planner = _roomy_planner(vmap)

    class Update:
        lo, hi, changed_voxels = np.array([3, 3, 3]), np.array([5, 5, 5]), 4

    planner.note_update(Update())
    assert planner.validity._dirty and planner.roomy._dirty
