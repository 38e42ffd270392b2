"""The API's request and response bodies (pydantic). Units are in the field names; positions are
[x, y, z] in metres, world frame, z up. The core's dataclasses become these in `conversions` only."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from explorer.mission.config import DEFAULT_STRATEGY, STRATEGIES

MissionLifecycle = Literal["running", "finished", "aborted", "failed", "interrupted"]
RegionState = Literal["current", "explored", "unexplored", "infeasible"]
Vector3 = list[float]

TABLE_I_COLUMNS = (
    "frontier_time_s", "planning_time_s", "execution_time_s", "regions_explored", "regions_infeasible",
    "volume_free_m3", "volume_occupied_m3", "volume_total_m3", "exploration_time_s",
)


class ErrorOut(BaseModel):
    """Every error answer: `detail` is one line naming the field or header and what was expected."""

    detail: str


ERROR_MEANINGS = {
    400: "A malformed request: a Host header that is not this server's name, a Content-Length that is not "
         "a number, a Last-Event-ID that is not an event number, a body that is not multipart.",
    401: "The token is missing or wrong (required when the server listens off loopback).",
    403: "The request came from a page of another web origin (Origin / Sec-Fetch-Site), which may not change "
         "anything here.",
    404: "No such scene, mission, file or layer.",
    409: "A conflict: a mission is still flying, a scene of that name exists, a file is written when its "
         "mission ends.",
    413: "The request body is over its size limit (the limit is named).",
    422: "A value is invalid; `detail` names the field and what was expected.",
    507: "The server keeps as many uploaded scenes as it may (max_uploaded_scenes); remove one from its data dir.",
}


def error_responses(*codes: int) -> dict[int | str, dict[str, Any]]:
    """The `responses` of a route for the error `codes` it may answer, each `{"detail": "..."}`."""
    return {code: {"model": ErrorOut, "description": ERROR_MEANINGS[code]} for code in codes}


class Health(BaseModel):
    status: Literal["ok"] = "ok"
    version: str
    mission_running: bool
    current_mission: str | None
    viser_url: str | None
    token_required: bool
    default_scene: str


class PresetOut(BaseModel):
    name: str
    budget_s: float | None


class HazardOut(BaseModel):
    name: str
    min: Vector3
    max: Vector3
    gas: str | None
    vision: str | None


class SceneSummary(BaseModel):
    name: str
    description: str
    origin: Literal["bundled", "uploaded"]
    presets: list[PresetOut]


class SceneDetail(SceneSummary):
    bounds_min: Vector3
    bounds_max: Vector3
    start: Vector3
    hazards: list[HazardOut]
    mesh_triangles: int
    robot: dict[str, float]
    sensor: dict[str, float]
    reachable_free_volume_m3: float | None
    feasible_free_volume_m3: float | None
    ground_truth_resolution_m: float | None


NAME_PATTERN = r"^[A-Za-z0-9_-]{1,64}$"
SPEED_RANGE = (0.1, 10000.0)  # below it a mission's clock crawls (1e-38 held the runner for minutes)
Strategy = Literal[STRATEGIES]  # type: ignore[valid-type]
_SPEED_SCHEMA: dict[str, Any] = {"anyOf": [
    {"const": 0}, {"type": "number", "minimum": SPEED_RANGE[0], "maximum": SPEED_RANGE[1]}, {"type": "null"}]}


class MissionCreate(BaseModel):
    """A mission request. Give a scene `preset` or a `budget_s` (or neither: battery only).
    `speed`: simulated seconds per wall second (1 = real time), from 0.1 to 10000; null or 0 = as fast
    as possible."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True, json_schema_extra={
        "not": {"required": ["preset", "budget_s"], "properties": {"preset": {"type": "string"},
                                                                  "budget_s": {"type": "number"}}}})

    scene: str = Field(pattern=NAME_PATTERN)
    strategy: Strategy = DEFAULT_STRATEGY  # type: ignore[assignment]
    preset: str | None = Field(None, pattern=NAME_PATTERN)
    budget_s: float | None = Field(None, ge=0.001, le=86400)
    speed: float | None = Field(None, json_schema_extra=_SPEED_SCHEMA)
    seed: int = Field(0, ge=0, le=2**31 - 1)

    @field_validator("speed")
    @classmethod
    def _speed_in_range(cls, value: float | None) -> float | None:
        if value is None or value == 0 or SPEED_RANGE[0] <= value <= SPEED_RANGE[1]:
            return value
        raise ValueError(f"expected 0 or null (as fast as possible) or a factor from {SPEED_RANGE[0]:g} to "
                         f"{SPEED_RANGE[1]:g}, got {value:g}")

    @model_validator(mode="after")
    def _preset_or_budget(self) -> MissionCreate:
        if self.preset is not None and self.budget_s is not None:
            raise ValueError("give either preset or budget_s, not both")
        return self


class MissionCreated(BaseModel):
    id: str
    state: MissionLifecycle
    events_url: str


class ControlOut(BaseModel):
    """The answer to abort / recall: `accepted` is False when the mission was not flying (idempotent)."""

    id: str
    action: Literal["abort", "recall"]
    accepted: bool
    state: MissionLifecycle
    message: str


class DecisionOut(BaseModel):
    time_s: float
    formula: str
    chosen: str | None
    route: list[str]
    explanation: dict[str, Any]


class LiveStatus(BaseModel):
    phase: str = ""
    message: str = ""
    time_s: float = 0.0
    position: Vector3 | None = None
    battery_remaining_s: float | None = None
    coverage: float | None = None
    free_volume_m3: float | None = None
    current_region: str | None = None
    path_length_m: float | None = None


class MissionSummary(BaseModel):
    id: str
    scene: str
    strategy: str
    preset: str | None
    budget_s: float | None
    speed: float | None
    seed: int
    state: MissionLifecycle
    end_reason: str | None
    error: str | None
    created_at: float
    ended_at: float | None
    metrics: dict[str, Any]


class MissionDetail(MissionSummary):
    status: LiveStatus | None
    last_decision: DecisionOut | None
    coverage_curve: list[list[float]]
    event_count: int
    downloads: dict[str, str]


class GraphNode(BaseModel):
    id: str
    type: str
    position: Vector3
    state: RegionState
    label: str
    predicates: dict[str, Any]
    explanation: Any = None
    chosen: bool = False


class GraphEdge(BaseModel):
    source: str
    target: str


class GraphOut(BaseModel):
    mission_id: str
    nodes: list[GraphNode]
    edges: list[GraphEdge]
    robot_region: str | None
    decision: DecisionOut | None
    time_s: float


class ReportOut(BaseModel):
    mission_id: str
    scene: str
    strategy: str
    state: MissionLifecycle
    end_reason: str | None
    table_row: dict[str, Any]
    metrics: dict[str, Any]
    coverage_curve: list[list[float]]


class LayerOut(BaseModel):
    name: str
    label: str
    visible: bool


class LayerUpdate(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    visible: bool


class CameraOut(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    follow: bool


class TimelineMark(BaseModel):
    time_s: float
    kind: Literal["decision", "phase", "intervention", "end"]
    label: str


class TimelineOut(BaseModel):
    """A recorded mission's timeline: its length in simulated seconds, the moments worth a mark, the
    coverage curve, the interventions; `torn`: the recording was cut off by a crash (it holds what was
    written before)."""

    mission_id: str
    duration_s: float
    marks: list[TimelineMark]
    coverage_curve: list[list[float]]
    torn: bool
    end_reason: str | None
    interventions: list[dict[str, Any]]


class FrameOut(BaseModel):
    """A recorded mission at `time_s`: what the live API said then (status, last decision, graph,
    coverage so far, interventions so far) and how many map points were known."""

    mission_id: str
    time_s: float
    duration_s: float
    status: LiveStatus | None
    last_decision: DecisionOut | None
    graph: dict[str, Any]
    coverage_curve: list[list[float]]
    interventions: list[dict[str, Any]]
    points: int


class ReplayShow(BaseModel):
    """Show a recorded mission at `time_s` in the 3D view."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    mission_id: str = Field(pattern=r"^[A-Za-z0-9_-]{1,64}$")
    time_s: float = Field(ge=0, le=7 * 86400)


# -- interventions and rules -------------------------------------------------------------------------

FiniteVector3 = list[float]
REGION_PATTERN = r"^[A-Za-z][A-Za-z0-9_]{0,63}$"
MAX_RULES_CHARS = 60_000


class NoGoIn(BaseModel):
    """A no-go box: corners `min` and `max` [x, y, z] metres (world frame); `name` (optional) labels it."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)
    action: Literal["no_go"]
    name: str | None = Field(None, pattern=r"^[A-Za-z0-9_-]{1,32}$")
    min: FiniteVector3 = Field(min_length=3, max_length=3)
    max: FiniteVector3 = Field(min_length=3, max_length=3)

    @model_validator(mode="after")
    def _a_box(self) -> NoGoIn:
        if any(abs(v) > 1e5 for v in (*self.min, *self.max)):
            raise ValueError("min, max: coordinates beyond 100 km")
        if any(b - a < 0.05 for a, b in zip(sorted(self.min), sorted(self.max), strict=True)) or \
                any(abs(b - a) < 0.05 for a, b in zip(self.min, self.max, strict=True)):
            raise ValueError("min, max: the box must be at least 0.05 m on every side")
        return self


class PreferIn(BaseModel):
    """Explore region `region` next."""

    model_config = ConfigDict(extra="forbid", strict=True)
    action: Literal["prefer"]
    region: str = Field(pattern=REGION_PATTERN)


class BudgetIn(BaseModel):
    """A new flight-time budget for the whole mission, from its start (seconds)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)
    action: Literal["budget"]
    budget_s: float = Field(ge=1, le=86400)


InterventionIn = Annotated[NoGoIn | PreferIn | BudgetIn, Field(discriminator="action")]
"""One of the operator's interventions in a flying mission, told apart by `action`."""


class InterventionOut(BaseModel):
    """`accepted`: handed to the flying mission, which takes it before its next event (its
    `intervention` event, on the live stream and the feed, says what it changed)."""

    id: str
    action: Literal["no_go", "prefer", "budget", "rules"]
    accepted: bool
    message: str


class RulesIn(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    source: str = Field(min_length=1, max_length=MAX_RULES_CHARS)


class RulesOut(BaseModel):
    """The rules in use in place of rules.lp (`custom`: changed from the console); `applied_to`: the
    flying mission that takes them too, if any."""

    source: str
    custom: bool
    applied_to: str | None = None
