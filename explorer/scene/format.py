"""The scene.yaml format: strict validation of the parsed yaml into the model's dataclasses.

Every error is a `SceneError(file, field, message)` whose field is a path such as `hazards[1].box.min`
and whose message says what was expected. See docs/scene-format.md for the reference.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from explorer.errors import SceneError
from explorer.scene.model import (
    GAS_VALUES,
    VISION_VALUES,
    Box,
    ChamberSpec,
    Hazard,
    MissionPreset,
    NetworkSpec,
    RobotSpec,
    SensorSpec,
    TunnelSpec,
)

NAME_PATTERN = re.compile(r"^[A-Za-z0-9_-]+$")
TOP_KEYS = {
    "name", "description", "mesh", "network", "start", "bounds", "hazards", "robot", "sensor", "missions",
}
ROBOT_KEYS = {"radius": "radius_m", "max_speed_mps": "max_speed_mps", "endurance_s": "endurance_s"}
SENSOR_KEYS = ("range_m", "h_fov_deg", "v_fov_deg", "h_res_deg", "v_res_deg", "rate_hz", "noise_std_m")
DEFAULT_MISSIONS = {"unlimited": MissionPreset("unlimited", None)}


class Checker:
    """Validates pieces of one file's yaml; `fail` raises a SceneError naming that file."""

    def __init__(self, file: str) -> None:
        self.file = file

    def fail(self, field: str | None, message: str) -> SceneError:
        return SceneError(self.file, field, message)

    def mapping(self, value: Any, field: str, allowed: set[str], required: frozenset[str] | set[str] = frozenset()
                ) -> dict:
        if not isinstance(value, dict):
            raise self.fail(field or None, f"expected a mapping, got {_kind(value)}")
        for key in value:
            if not isinstance(key, str) or key not in allowed:
                expected = ", ".join(sorted(allowed))
                raise self.fail(_join(field, str(key)), f"unknown key; expected one of: {expected}")
        for key in sorted(required):
            if key not in value:
                raise self.fail(_join(field, key), "missing required key")
        return value

    def number(self, value: Any, field: str, positive: bool = False, minimum: float | None = None,
               maximum: float | None = None) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
            raise self.fail(field, f"expected a number, got {_kind(value)}")
        if positive and value <= 0:
            raise self.fail(field, f"expected a number > 0, got {value}")
        if minimum is not None and value < minimum:
            raise self.fail(field, f"expected a number >= {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise self.fail(field, f"expected a number <= {maximum}, got {value}")
        return float(value)

    def integer(self, value: Any, field: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(field, f"expected an integer, got {_kind(value)}")
        return int(value)

    def string(self, value: Any, field: str) -> str:
        if not isinstance(value, str):
            raise self.fail(field, f"expected a string, got {_kind(value)}")
        return value

    def name(self, value: Any, field: str) -> str:
        text = self.string(value, field)
        if not NAME_PATTERN.match(text):
            raise self.fail(field, f"expected letters, digits, '-' and '_' only, got {text!r}")
        return text

    def vec3(self, value: Any, field: str, positive: bool = False) -> np.ndarray:
        if not isinstance(value, list | tuple) or len(value) != 3:
            raise self.fail(field, f"expected a list of 3 numbers [x, y, z], got {_kind(value)}")
        return np.array([self.number(v, f"{field}[{i}]", positive=positive) for i, v in enumerate(value)])

    def box(self, value: Any, field: str) -> Box:
        self.mapping(value, field, {"min", "max"}, {"min", "max"})
        lo, hi = self.vec3(value["min"], f"{field}.min"), self.vec3(value["max"], f"{field}.max")
        for axis, label in enumerate("xyz"):
            if lo[axis] >= hi[axis]:
                raise self.fail(f"{field}.min", f"expected min < max on every axis; {label}: "
                                f"min {lo[axis]:g} >= max {hi[axis]:g}")
        return Box(lo, hi)


def _kind(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({value})"
    if isinstance(value, str):
        return f"a string ({value!r})"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping"
    return f"{type(value).__name__} ({value!r})"


def _join(parent: str, key: str) -> str:
    return f"{parent}.{key}" if parent else key


def parse_network(c: Checker, value: Any) -> NetworkSpec:
    c.mapping(value, "network", {"seed", "nodes", "tunnels", "chambers", "roughness"}, {"nodes", "tunnels"})
    seed = c.integer(value.get("seed", 0), "network.seed")
    nodes_raw = value["nodes"]
    if not isinstance(nodes_raw, dict):
        raise c.fail("network.nodes", f"expected a mapping of node name to [x, y, z], got {_kind(nodes_raw)}")
    if not nodes_raw:
        raise c.fail("network.nodes", "expected at least one node")
    nodes: dict[str, tuple[float, float, float]] = {}
    for key, pos in nodes_raw.items():
        c.name(str(key), f"network.nodes.{key}")
        x, y, z = (float(v) for v in c.vec3(pos, f"network.nodes.{key}"))
        nodes[str(key)] = (x, y, z)
    tunnels_raw = value["tunnels"]
    if not isinstance(tunnels_raw, list) or not tunnels_raw:
        raise c.fail("network.tunnels", f"expected a non-empty list of tunnels, got {_kind(tunnels_raw)}")
    tunnels = []
    for i, t in enumerate(tunnels_raw):
        f = f"network.tunnels[{i}]"
        c.mapping(t, f, {"from", "to", "width", "height"}, {"from", "to", "width", "height"})
        ends = []
        for key in ("from", "to"):
            node = c.string(t[key], f"{f}.{key}")
            if node not in nodes:
                raise c.fail(f"{f}.{key}", f"unknown node {node!r}; expected one of: {', '.join(nodes)}")
            ends.append(node)
        if ends[0] == ends[1] or np.allclose(nodes[ends[0]], nodes[ends[1]]):
            raise c.fail(f"{f}.to", "expected a node at another position than 'from'")
        tunnels.append(TunnelSpec(ends[0], ends[1], c.number(t["width"], f"{f}.width", positive=True),
                                  c.number(t["height"], f"{f}.height", positive=True)))
    chambers_raw = value.get("chambers", [])
    if not isinstance(chambers_raw, list):
        raise c.fail("network.chambers", f"expected a list, got {_kind(chambers_raw)}")
    chambers = []
    for i, ch in enumerate(chambers_raw):
        f = f"network.chambers[{i}]"
        c.mapping(ch, f, {"at", "size"}, {"at", "size"})
        at = c.string(ch["at"], f"{f}.at")
        if at not in nodes:
            raise c.fail(f"{f}.at", f"unknown node {at!r}; expected one of: {', '.join(nodes)}")
        size = c.vec3(ch["size"], f"{f}.size", positive=True)
        chambers.append(ChamberSpec(at, (float(size[0]), float(size[1]), float(size[2]))))
    roughness = c.number(value.get("roughness", 0.0), "network.roughness", minimum=0.0, maximum=1.0)
    return NetworkSpec(seed=seed, nodes=nodes, tunnels=tuple(tunnels), chambers=tuple(chambers),
                       roughness_m=roughness)


def parse_hazards(c: Checker, value: Any) -> tuple[Hazard, ...]:
    if value is None:
        return ()
    if not isinstance(value, list):
        raise c.fail("hazards", f"expected a list of hazards, got {_kind(value)}")
    hazards, names = [], set()
    for i, h in enumerate(value):
        f = f"hazards[{i}]"
        c.mapping(h, f, {"name", "box", "gas", "vision"}, {"name", "box"})
        name = c.name(h["name"], f"{f}.name")
        if name in names:
            raise c.fail(f"{f}.name", f"duplicate hazard name {name!r}")
        names.add(name)
        box = c.box(h["box"], f"{f}.box")
        gas, vision = h.get("gas"), h.get("vision")
        if gas is not None and gas not in GAS_VALUES:
            raise c.fail(f"{f}.gas", f"expected one of {' | '.join(GAS_VALUES)}, got {_kind(gas)}")
        if vision is not None and vision not in VISION_VALUES:
            raise c.fail(f"{f}.vision", f"expected one of {' | '.join(VISION_VALUES)}, got {_kind(vision)}")
        if gas is None and vision is None:
            raise c.fail(f, "expected at least one of 'gas' or 'vision'")
        hazards.append(Hazard(name=name, box=box, gas=gas, vision=vision))
    return tuple(hazards)


def parse_robot(c: Checker, value: Any) -> RobotSpec:
    if value is None:
        return RobotSpec()
    c.mapping(value, "robot", set(ROBOT_KEYS))
    return RobotSpec(**{ROBOT_KEYS[k]: c.number(v, f"robot.{k}", positive=True) for k, v in value.items()})


def parse_sensor(c: Checker, value: Any) -> SensorSpec:
    if value is None:
        return SensorSpec()
    c.mapping(value, "sensor", set(SENSOR_KEYS))
    limits = {"h_fov_deg": 360.0, "v_fov_deg": 180.0}
    fields = {}
    for key, v in value.items():
        if key == "noise_std_m":
            fields[key] = c.number(v, f"sensor.{key}", minimum=0.0)
        else:
            fields[key] = c.number(v, f"sensor.{key}", positive=True, maximum=limits.get(key))
    return SensorSpec(**fields)


def parse_missions(c: Checker, value: Any) -> dict[str, MissionPreset]:
    if value is None:
        return dict(DEFAULT_MISSIONS)
    if not isinstance(value, dict) or not value:
        raise c.fail("missions", f"expected a non-empty mapping of preset names, got {_kind(value)}")
    missions = {}
    for key, preset in value.items():
        name = c.name(key, f"missions.{key}")
        c.mapping(preset, f"missions.{name}", {"budget_s"}, {"budget_s"})
        budget = preset["budget_s"]
        missions[name] = MissionPreset(
            name, None if budget is None else c.number(budget, f"missions.{name}.budget_s", positive=True)
        )
    return missions
