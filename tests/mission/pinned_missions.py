"""The pinned missions: fourteen missions flown at a fixed think time, whose trajectories are kept in
`pinned/` so that a change to the code can show it flies them bit for bit (or, when it must change a
mission, say so in its own commit and record them again).

Record them anew with `python tests/mission/pinned_missions.py [NAME ...]`.
"""

from __future__ import annotations

import json
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from explorer.common.events import DecisionEvent
from explorer.mission import Mission, MissionConfig
from explorer.scene import load_scene
from explorer.scene.generator import generate_scene, write_scene

PINNED_DIR = Path(__file__).parent / "pinned"
THINK_TIME_S = 0.05


@dataclass(frozen=True)
class PinnedMission:
    """One pinned mission: a bundled scene by name, or `generated:SIZE:SEED` for a generated mine."""

    scene: str
    strategy: str
    preset: str | None = None
    seed: int = 0

    @property
    def name(self) -> str:
        return f"{self.scene.replace(':', '-')}_{self.preset or 'none'}_{self.strategy}_s{self.seed}"


PINNED = (
    PinnedMission("mine", "semantic", "problem-1"),
    PinnedMission("mine", "frontier", "problem-2", seed=1),
    PinnedMission("mine", "nearest", "problem-3", seed=2),
    PinnedMission("mine", "semantic", "problem-4", seed=3),
    PinnedMission("mine-loops", "semantic", "problem-5", seed=1),
    PinnedMission("mine-loops", "nearest", "problem-5"),
    PinnedMission("tjunction", "frontier"),
    PinnedMission("corridor", "semantic"),
    PinnedMission("generated:small:1", "semantic"),
    PinnedMission("generated:small:1", "frontier"),
    PinnedMission("generated:small:2", "nearest"),
    PinnedMission("generated:small:3", "semantic", seed=4),
    PinnedMission("mine", "tour", "problem-3", seed=5),
    PinnedMission("generated:small:2", "tour"),
)


def load_pinned_scene(scene: str, work_dir: Path):
    """A bundled scene, or a generated mine written into `work_dir` first."""
    if scene.startswith("generated:"):
        _, size, seed = scene.split(":")
        folder = work_dir / scene.replace(":", "-")
        if not folder.exists():
            write_scene(generate_scene(int(seed), size), folder)
        return load_scene(folder)
    return load_scene(scene)


def fly_pinned(pin: PinnedMission, work_dir: Path) -> dict:
    """Fly `pin` at the fixed think time; returns what is pinned of it."""
    scene = load_pinned_scene(pin.scene, work_dir)
    budget = scene.missions[pin.preset].budget_s if pin.preset else None
    mission = Mission(scene, MissionConfig(strategy=pin.strategy, budget_s=budget, seed=pin.seed,
                                           think_time_s=THINK_TIME_S), preset=pin.preset)
    chosen = [e.chosen for e in mission.run() if isinstance(e, DecisionEvent)]
    metrics = mission.metrics()
    return {"trajectory": mission.trajectory, "decisions": chosen, "planner_calls": metrics.planner_calls,
            "end_reason": metrics.end_reason, "returned_home": metrics.returned_home}


def record(names: list[str] | None = None) -> None:
    PINNED_DIR.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for pin in PINNED:
            if names and pin.name not in names:
                continue
            flown = fly_pinned(pin, Path(tmp))
            np.save(PINNED_DIR / f"{pin.name}.npy", flown.pop("trajectory"))
            (PINNED_DIR / f"{pin.name}.json").write_text(json.dumps(flown, indent=1) + "\n")
            print(f"{pin.name}: {flown['end_reason']}, {flown['planner_calls']} planner calls", file=sys.stderr)


if __name__ == "__main__":
    record(sys.argv[1:] or None)
