"""The scene.yaml format: strict validation of the parsed yaml into the model's dataclasses.

Every error is a `SceneError(file, field, message)` whose field is a path such as `hazards[1].box.min`
and whose message says what was expected. See docs/scene-format.md for the reference.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from explorer.errors import SceneError
from explorer.scene import limits as cost
from explorer.scene.limits import DEFAULT_LIMITS, SceneLimits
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
# (minimum, maximum) of every scalar a scene may set: a value outside is refused, so that no number can
# stall the clock (a speed of 1e-38 m/s), overflow an array size or be read as infinity downstream.
ROBOT_RANGES = {"radius": (0.05, 5.0), "max_speed_mps": (0.05, 20.0), "endurance_s": (1.0, 86_400.0)}
SENSOR_RANGES = {"range_m": (0.1, 100.0), "h_fov_deg": (0.1, 360.0), "v_fov_deg": (0.1, 180.0),
                 "h_res_deg": (0.01, 45.0), "v_res_deg": (0.01, 45.0), "rate_hz": (0.1, 50.0),
                 "noise_std_m": (0.0, 1.0)}
SIZE_RANGE_M = (0.05, 1000.0)       # tunnel width / height, chamber sides
BUDGET_RANGE_S = (1e-3, 86_400.0)   # a preset's budget_s
SEED_RANGE = (0, 2**32 - 1)
DEFAULT_MISSIONS = {"unlimited": MissionPreset("unlimited", None)}


class Checker:
    """Validates pieces of one file's yaml; `fail` raises a SceneError naming that file. `limits`: the
    caps the scene is held to (positions within `limits.max_coordinate_m`)."""

    def __init__(self, file: str, limits: SceneLimits = DEFAULT_LIMITS) -> None:
        self.file = file
        self.limits = limits

    def fail(self, field: str | None, message: str) -> SceneError:
        return SceneError(self.file, field, message)

    def mapping(self, value: Any, field: str, allowed: set[str], required: frozenset[str] | set[str] = frozenset()
                ) -> dict:
        if not isinstance(value, dict):
            raise self.fail(field or None, f"expected a mapping, got {_kind(value)}")
        for key in value:
            if not isinstance(key, str) or key not in allowed:
                expected = ", ".join(sorted(allowed))
                raise self.fail(_join(field, _clip(str(key), 40)), f"unknown key; expected one of: {expected}")
        for key in sorted(required):
            if key not in value:
                raise self.fail(_join(field, key), "missing required key")
        return value

    def number(self, value: Any, field: str, positive: bool = False, minimum: float | None = None,
               maximum: float | None = None) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(field, f"expected a number, got {_kind(value)}")
        try:
            number = float(value)
        except OverflowError:  # an integer of hundreds of digits
            raise self.fail(field, f"expected a number, got an integer of {len(str(abs(value)))} digits") from None
        if not math.isfinite(number):
            raise self.fail(field, f"expected a finite number, got {number}")
        if positive and number <= 0:
            raise self.fail(field, f"expected a number > 0, got {number:g}")
        if minimum is not None and number < minimum:
            raise self.fail(field, f"expected a number >= {minimum:g}, got {number:g}")
        if maximum is not None and number > maximum:
            raise self.fail(field, f"expected a number <= {maximum:g}, got {number:g}")
        return number

    def integer(self, value: Any, field: str, minimum: int | None = None, maximum: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(field, f"expected an integer, got {_kind(value)}")
        if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
            raise self.fail(field, f"expected an integer from {minimum} to {maximum}, got {_kind(value)}")
        return int(value)

    def count(self, items: Any, field: str, limit: int, limit_name: str) -> None:
        """Refuse a list or mapping of more than `limit` entries (the cap `limit_name`)."""
        if len(items) > limit:
            raise self.fail(field, f"{len(items)} entries, more than the limit of {limit} ({limit_name})")

    def string(self, value: Any, field: str) -> str:
        if not isinstance(value, str):
            raise self.fail(field, f"expected a string, got {_kind(value)}")
        return value

    def name(self, value: Any, field: str) -> str:
        text = self.string(value, field)
        if not NAME_PATTERN.match(text):
            raise self.fail(field, f"expected letters, digits, '-' and '_' only, got {_clip(repr(text))}")
        return text

    def vec3(self, value: Any, field: str, positive: bool = False, size: bool = False) -> np.ndarray:
        """[x, y, z] metres: a position (each within +-`limits.max_coordinate_m`) or, with `size`, the
        sides of a box (each in SIZE_RANGE_M)."""
        if not isinstance(value, list | tuple) or len(value) != 3:
            raise self.fail(field, f"expected a list of 3 numbers [x, y, z], got {_kind(value)}")
        lo, hi = SIZE_RANGE_M if size else (-self.limits.max_coordinate_m, self.limits.max_coordinate_m)
        return np.array([self.number(v, f"{field}[{i}]", positive=positive, minimum=lo, maximum=hi)
                         for i, v in enumerate(value)])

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
        return f"a string ({_clip(repr(value))})"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, int) and len(str(abs(value))) > 20:
        return f"an integer of {len(str(abs(value)))} digits"
    return f"{type(value).__name__} ({_clip(repr(value))})"


def _clip(text: str, limit: int = 60) -> str:
    return text if len(text) <= limit else text[:limit] + "..."


def _join(parent: str, key: str) -> str:
    return f"{parent}.{key}" if parent else key


def parse_network(c: Checker, value: Any) -> NetworkSpec:
    c.mapping(value, "network", {"seed", "nodes", "tunnels", "chambers", "roughness"}, {"nodes", "tunnels"})
    seed = c.integer(value.get("seed", 0), "network.seed", *SEED_RANGE)
    nodes_raw = value["nodes"]
    if not isinstance(nodes_raw, dict):
        raise c.fail("network.nodes", f"expected a mapping of node name to [x, y, z], got {_kind(nodes_raw)}")
    if not nodes_raw:
        raise c.fail("network.nodes", "expected at least one node")
    items = c.limits.max_network_items
    c.count(nodes_raw, "network.nodes", items, "max_network_items")
    nodes: dict[str, tuple[float, float, float]] = {}
    for key, pos in nodes_raw.items():
        label = _clip(str(key), 40)
        c.name(str(key), f"network.nodes.{label}")
        x, y, z = (float(v) for v in c.vec3(pos, f"network.nodes.{label}"))
        nodes[str(key)] = (x, y, z)
    tunnels_raw = value["tunnels"]
    if not isinstance(tunnels_raw, list) or not tunnels_raw:
        raise c.fail("network.tunnels", f"expected a non-empty list of tunnels, got {_kind(tunnels_raw)}")
    c.count(tunnels_raw, "network.tunnels", items, "max_network_items")
    tunnels = []
    for i, t in enumerate(tunnels_raw):
        f = f"network.tunnels[{i}]"
        c.mapping(t, f, {"from", "to", "width", "height"}, {"from", "to", "width", "height"})
        ends = []
        for key in ("from", "to"):
            node = c.string(t[key], f"{f}.{key}")
            if node not in nodes:
                raise c.fail(f"{f}.{key}", f"unknown node {_clip(repr(node))}; expected one of: {_names(nodes)}")
            ends.append(node)
        if ends[0] == ends[1] or np.allclose(nodes[ends[0]], nodes[ends[1]]):
            raise c.fail(f"{f}.to", "expected a node at another position than 'from'")
        tunnels.append(TunnelSpec(ends[0], ends[1], c.number(t["width"], f"{f}.width", *_size()),
                                  c.number(t["height"], f"{f}.height", *_size())))
    chambers_raw = value.get("chambers", [])
    if not isinstance(chambers_raw, list):
        raise c.fail("network.chambers", f"expected a list, got {_kind(chambers_raw)}")
    c.count(chambers_raw, "network.chambers", items, "max_network_items")
    chambers = []
    for i, ch in enumerate(chambers_raw):
        f = f"network.chambers[{i}]"
        c.mapping(ch, f, {"at", "size"}, {"at", "size"})
        at = c.string(ch["at"], f"{f}.at")
        if at not in nodes:
            raise c.fail(f"{f}.at", f"unknown node {_clip(repr(at))}; expected one of: {_names(nodes)}")
        size = c.vec3(ch["size"], f"{f}.size", positive=True, size=True)
        chambers.append(ChamberSpec(at, (float(size[0]), float(size[1]), float(size[2]))))
    roughness = c.number(value.get("roughness", 0.0), "network.roughness", minimum=0.0, maximum=1.0)
    return NetworkSpec(seed=seed, nodes=nodes, tunnels=tuple(tunnels), chambers=tuple(chambers),
                       roughness_m=roughness)


def parse_hazards(c: Checker, value: Any) -> tuple[Hazard, ...]:
    if value is None:
        return ()
    if not isinstance(value, list):
        raise c.fail("hazards", f"expected a list of hazards, got {_kind(value)}")
    c.count(value, "hazards", c.limits.max_hazards, "max_hazards")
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
    return RobotSpec(**{ROBOT_KEYS[k]: c.number(v, f"robot.{k}", positive=True, minimum=ROBOT_RANGES[k][0],
                                                maximum=ROBOT_RANGES[k][1]) for k, v in value.items()})


def parse_sensor(c: Checker, value: Any) -> SensorSpec:
    if value is None:
        return SensorSpec()
    c.mapping(value, "sensor", set(SENSOR_KEYS))
    fields = {}
    for key, v in value.items():
        lo, hi = SENSOR_RANGES[key]
        fields[key] = c.number(v, f"sensor.{key}", positive=key != "noise_std_m", minimum=lo, maximum=hi)
    spec = SensorSpec(**fields)
    rays = cost.rays_per_scan(spec)
    if rays > c.limits.max_rays_per_scan:
        field = "sensor.h_res_deg" if "h_res_deg" in fields or "v_res_deg" not in fields else "sensor.v_res_deg"
        raise c.fail(field, f"{spec.h_res_deg:g} x {spec.v_res_deg:g} degree steps over {spec.h_fov_deg:g} x "
                     f"{spec.v_fov_deg:g} degrees make {rays:.3g} rays per scan, more than the limit of "
                     f"{c.limits.max_rays_per_scan} (max_rays_per_scan)")
    return spec


def parse_missions(c: Checker, value: Any) -> dict[str, MissionPreset]:
    if value is None:
        return dict(DEFAULT_MISSIONS)
    if not isinstance(value, dict) or not value:
        raise c.fail("missions", f"expected a non-empty mapping of preset names, got {_kind(value)}")
    c.count(value, "missions", c.limits.max_presets, "max_presets")
    missions = {}
    for key, preset in value.items():
        name = c.name(key, f"missions.{key}")
        c.mapping(preset, f"missions.{name}", {"budget_s"}, {"budget_s"})
        budget = preset["budget_s"]
        missions[name] = MissionPreset(
            name, None if budget is None else c.number(budget, f"missions.{name}.budget_s", positive=True,
                                                       minimum=BUDGET_RANGE_S[0], maximum=BUDGET_RANGE_S[1])
        )
    return missions


def _size() -> tuple[bool, float, float]:
    """`number`'s (positive, minimum, maximum) for a tunnel's or chamber's side."""
    return True, SIZE_RANGE_M[0], SIZE_RANGE_M[1]


def _names(known: dict) -> str:
    names = list(known)
    shown = ", ".join(names[:12])
    return shown + (f", ... ({len(names)} in all)" if len(names) > 12 else "")


def check_box_cost(c: Checker, lo: np.ndarray, hi: np.ndarray, field: str) -> None:
    """The explored box `lo`..`hi` ((3,) metres; `field` names where it comes from): no side longer than
    `max_extent_m`, no more ground-truth voxels than `max_truth_voxels`."""
    limits = c.limits
    sides = np.asarray(hi, float) - np.asarray(lo, float)
    axis = int(np.argmax(sides))
    if sides[axis] > limits.max_extent_m:
        raise c.fail(field, f"the scene is {sides[axis]:.0f} m long along {'xyz'[axis]}, more than the limit of "
                     f"{limits.max_extent_m:g} m (max_extent_m)")
    voxels = cost.truth_voxels(lo, hi, limits.truth_resolution_m)
    if voxels > limits.max_truth_voxels:
        raise c.fail(field, f"the box {np.round(sides, 1).tolist()} m holds {voxels / 1e6:.0f} M voxels of "
                     f"{limits.truth_resolution_m:g} m, more than the limit of {limits.max_truth_voxels / 1e6:g} M "
                     "(max_truth_voxels)")


def check_network_cost(c: Checker, spec: NetworkSpec, bounds: tuple[np.ndarray, np.ndarray] | None) -> None:
    """What meshing `spec` would cost, from its numbers alone: the summed tunnel length, the box around
    it (when the scene has no bounds, that box is the explored one) and the estimated triangles."""
    limits = c.limits
    length = cost.tunnel_length_m(spec)
    if length > limits.max_tunnel_length_m:
        raise c.fail("network.tunnels", f"the tunnels are {length:.0f} m long in all, more than the limit of "
                     f"{limits.max_tunnel_length_m:g} m (max_tunnel_length_m)")
    if bounds is None:
        lo, hi = cost.network_box(spec)
        check_box_cost(c, lo, hi, "network")
    triangles = cost.estimated_triangles(spec)
    if triangles > limits.max_triangles:
        raise c.fail("network", f"its walls would mesh into about {triangles / 1e6:.1f} M triangles, more than "
                     f"the limit of {limits.max_triangles / 1e6:g} M (max_triangles)")


def check_triangles(c: Checker, triangles: int, field: str) -> None:
    if triangles > c.limits.max_triangles:
        raise c.fail(field, f"{triangles} triangles, more than the limit of {c.limits.max_triangles} "
                     "(max_triangles)")
