"""Scenarios: every world parameter (docs/models.md), validated, loaded from TOML.

A ``Scenario`` is a frozen pydantic model with one section per concern. It is
the Python-side description of a world; ``swarm.params.world_params`` turns it
into the ``NamedTuple`` the kernels read. Unknown keys are refused with the key
path and the closest valid name; out-of-range values with the path and range.

>>> s = Scenario()
>>> s.robots.count, s.pucks.layout, s.arena.width
(2, 'grid', 1.5)
>>> apply_overrides(s, ["robots.count=3"]).robots.count
3
"""

from __future__ import annotations

import difflib
import math
import sys
from pathlib import Path
from typing import Annotated, Any, Literal, NamedTuple

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

import numpy as np
import tomli_w


class ScenarioError(ValueError):
    """A scenario that cannot be built; the message names the key path and the valid range."""


# ---- bounds that keep a run feasible (docs/models.md, "Limits") ---------------
#: m, the longest arena side accepted.
MAX_ARENA_SIDE = 10_000.0
#: robots in one scenario.
MAX_ROBOTS = 1_000_000
#: pucks in one scenario (any layout).
MAX_PUCKS = 10_000_000
#: static obstacles (each robot move tests every one).
MAX_OBSTACLES = 10_000
#: tries per robot or puck when placing them at random.
MAX_PLACEMENT_TRIES = 1_000_000
#: s, the longest time limit (about 116 days).
MAX_LIMIT_S = 1.0e7
#: pucks per puck-grid cell.
MAX_CELL_CAPACITY = 1 << 16
#: The puck grid has at least this many cells (unless its cells would be narrower than the
#: minimum side): sized to one cell per puck, a small world's grid is coarse (7 x 7 cells of
#: 0.21 m for the canonical 49 pucks) and a pile fills one cell, so every query near a pile
#: tests every puck of it. 4,096 cells give the canonical arena its finest grid (25 x 25 of
#: 0.06 m); larger worlds have about one cell per puck anyway. Any grid gives the same
#: results (queries are exact; ties are broken by puck index).
PUCK_GRID_MIN_CELLS = 4096
#: steps of one run (time.limit_s / time.dt).
MAX_STEPS = 1.0e9
#: Threads one run may use for its per-robot stages (engine.threads).
MAX_THREADS = 256
#: robot-steps of one run (robots x steps; about 10 h at ~360 ns per robot-step).
MAX_ROBOT_STEPS = 1.0e11
#: area fraction discs can cover at most (hexagonal packing, pi / sqrt(12)).
MAX_PACKING = math.pi / math.sqrt(12.0)
#: bytes a run may hold in memory (world, grids and records): 8 GiB.
MAX_MEMORY_BYTES = 8 * 2 ** 30
#: nesting depth of a scenario file's tables and arrays.
MAX_TOML_DEPTH = 16
#: bytes of a scenario file.
MAX_TOML_BYTES = 64 * 2 ** 20


def _admits_bool(annotation: Any) -> bool:
    """Whether a field's type accepts a boolean (then ``true`` is not refused)."""
    if annotation is bool:
        return True
    return any(_admits_bool(a) for a in getattr(annotation, "__args__", ()))


def _holds_bool(value: Any) -> bool:
    if isinstance(value, bool):
        return True
    if isinstance(value, (list, tuple)):
        return any(_holds_bool(v) for v in value)
    return False


class _Section(BaseModel):
    """A scenario section: unknown keys refused, floats finite, booleans not numbers."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_as_number(cls, value: Any, info: ValidationInfo) -> Any:
        field = cls.model_fields.get(info.field_name or "")
        if field is not None and not _admits_bool(field.annotation) and _holds_bool(value):
            raise ValueError("a boolean is not a valid value here; give a number")
        return value


class Arena(_Section):
    width: float = Field(1.5, gt=0, le=MAX_ARENA_SIDE, description="m [seed]")
    height: float = Field(1.5, gt=0, le=MAX_ARENA_SIDE, description="m [seed]")


class Robots(_Section):
    count: int = Field(2, ge=1, le=MAX_ROBOTS, description="robots [seed]")
    radius: float = Field(0.036, gt=0, description="m, disc radius R [seed]")
    v_max: float = Field(0.1, gt=0, description="m/s [default]")
    omega_max: float = Field(2.0, gt=0, description="rad/s [default]")
    start_poses: list[Annotated[list[float], Field(min_length=3, max_length=3)]] | None = Field(
        None, description="[[x, y, theta_rad], ...]; random poses when absent [seed]")
    placement_tries: int = Field(10_000, ge=1, le=MAX_PLACEMENT_TRIES,
                                 description="tries per robot for a free pose [default]")


class Time(_Section):
    dt: float = Field(0.1, gt=0, le=1.0, description="s, integration step [default]")
    control_period_s: float | None = Field(
        None, gt=0, le=1.0, description="s, the controllers' period: sense, decide and track "
        "once per period, commands held in between; a whole multiple of dt; none: dt [default]")
    limit_s: float = Field(8 * 3600.0, gt=0, le=MAX_LIMIT_S,
                           description="s, a run past it is censored [default]")
    record_every_s: float = Field(60.0, gt=0, description="s, record interval [seed]; "
                                  "longer than limit_s: only the start and the end")

    @model_validator(mode="after")
    def _intervals(self) -> Time:
        if self.record_every_s < self.dt:
            raise ValueError(f"record_every_s: {self.record_every_s} s is shorter than one "
                             f"step (time.dt = {self.dt} s); valid: >= {self.dt} s")
        if self.control_period_s is not None:
            k = self.control_period_s / self.dt
            if abs(k - round(k)) > 1e-9 * k or round(k) < 1:
                raise ValueError(f"control_period_s: {self.control_period_s} s is not a whole "
                                 f"multiple of time.dt = {self.dt} s; valid: k x {self.dt} s, "
                                 "k = 1, 2, ...")
        steps = self.limit_s / self.dt
        if steps > MAX_STEPS:
            raise ValueError(f"limit_s / dt: {self.limit_s} s / {self.dt} s = {steps:.3g} steps "
                             f"exceeds the limit of {MAX_STEPS:.3g} steps per run; raise "
                             "time.dt or lower time.limit_s")
        return self


class Pucks(_Section):
    radius: float = Field(0.015, gt=0, description="m [seed]")
    layout: Literal["grid", "random", "custom"] = Field("grid", description="[seed]: 7x7 grid")
    grid_rows: int = Field(7, ge=1, le=MAX_PUCKS, description="[seed]")
    grid_cols: int = Field(7, ge=1, le=MAX_PUCKS, description="[seed]")
    grid_spacing: float | None = Field(None, gt=0, description="m; default side/8 [default]")
    count: int = Field(49, ge=0, le=MAX_PUCKS,
                       description="pucks for the random layout [default]: as many as the grid")
    positions: list[Annotated[list[float], Field(min_length=2, max_length=2)]] | None = Field(
        None, description="[[x, y], ...] for the custom layout [option]")
    placement_tries: int = Field(10_000, ge=1, le=MAX_PLACEMENT_TRIES,
                                 description="tries per puck (random layout) [default]")
    allow_overlap: bool = Field(
        False, description="custom layout: accept pucks closer than one diameter (they start "
        "on the floor, level 0, as hand-built test worlds need); false refuses them [default]")

    @model_validator(mode="after")
    def _layout_fields(self) -> Pucks:
        """A field the chosen layout ignores must keep its default (else it is a mistake)."""
        used = {"grid": {"grid_rows", "grid_cols", "grid_spacing"},
                "random": {"count", "placement_tries"},
                "custom": {"positions", "allow_overlap"}}
        for name in sorted(set().union(*used.values()) - used[self.layout]):
            if getattr(self, name) != type(self).model_fields[name].default:
                users = [lay for lay, fields in used.items() if name in fields]
                raise ValueError(f"{name}: the {self.layout} layout ignores it (it is used by "
                                 f"the {users[0]} layout); remove it or set "
                                 f"pucks.layout = '{users[0]}'")
        if self.grid_rows * self.grid_cols > MAX_PUCKS:
            raise ValueError(f"grid_rows x grid_cols: {self.grid_rows * self.grid_cols} pucks "
                             f"exceed the limit of {MAX_PUCKS}")
        if self.positions is not None and len(self.positions) > MAX_PUCKS:
            raise ValueError(f"positions: {len(self.positions)} pucks exceed the limit of "
                             f"{MAX_PUCKS}")
        return self


class Sensors(_Section):
    ir_range: float = Field(0.072, gt=0, description="m beyond the body, = robot diameter [seed]")
    sector_width_deg: float = Field(36.0, gt=0, le=36.0, description="deg per sector [default]")
    concentration_range: float | None = Field(
        None, gt=0, description="m from the robot centre that the concentration detectors "
        "count; none = the whole arena [seed]; a finite range keeps their cost per robot "
        "constant in large arenas [option]")


class Gripper(_Section):
    mode: Literal["tsankova", "beckers"] = Field("tsankova", description="[seed] / [lit]")
    scoop_width: float | None = Field(
        None, gt=0, description="m, the U's opening; a puck is caught when it fits wholly, "
        "its centre within scoop_width / 2 - r of the axis; from one puck diameter to the "
        "robot's diameter; none = the mode's default: 3 r (tsankova: a centre within 0.5 r "
        "[seed]) or the robot's diameter (beckers [lit])")
    scoop_tolerance: float | None = Field(
        None, ge=0, description="older form of scoop_width, in puck radii off the axis "
        "(scoop_width = 2 r (1 + tolerance)); give one of the two [option]")
    ahead_angle_deg: float = Field(30.0, gt=0, lt=90.0,
                                   description="deg, puck-ahead cone [default]")
    ahead_reach: float = Field(1.0, gt=0, description="puck diameters beyond the gripper [default]")
    beckers_threshold: int = Field(3, ge=2, description="pucks that trigger release [lit]")


class Tracking(_Section):
    k_x: float = Field(10.0, ge=0, description="1/s, Kanayama [lit]")
    k_y: float = Field(64.0, ge=0, description="1/m^2, Kanayama [lit]")
    k_theta: float = Field(16.0, ge=0, description="1/m, Kanayama [lit]")
    max_lead_steps: float = Field(
        2.0, gt=0, description="reference lead before re-anchoring, in v_max x control period "
        "[default]")


class Clusters(_Section):
    gap_diameters: float = Field(1.0, ge=0, description="max edge gap, puck diameters [seed]")


class Goal(_Section):
    x: float
    y: float
    radius: float = Field(0.05, gt=0, description="m, reached when the centre is this close")


class Obstacle(_Section):
    kind: Literal["circle", "rect"]
    x: float
    y: float
    radius: float | None = Field(None, gt=0, description="m (circle)")
    width: float | None = Field(None, gt=0, description="m (rect)")
    height: float | None = Field(None, gt=0, description="m (rect)")
    angle_deg: float = Field(0.0, description="deg (rect), counter-clockwise")

    @model_validator(mode="after")
    def _shape_fields(self) -> Obstacle:
        if self.kind == "circle" and self.radius is None:
            raise ValueError("a circle obstacle needs 'radius' (> 0)")
        if self.kind == "rect" and (self.width is None or self.height is None):
            raise ValueError("a rect obstacle needs 'width' and 'height' (> 0)")
        return self


class Engine(_Section):
    puck_cell_capacity: int = Field(
        4, ge=1, le=MAX_CELL_CAPACITY, description="pucks per grid cell before overflow; a "
        "full cell doubles it [default: cells hold ~1 puck, piles grow the capacity]")
    conc_grid_min_pucks: int = Field(
        7_000, ge=0, description="pucks from which concentration uses the grid method (same "
        "counts; faster from ~7,000 pucks here) [default, measured crossover]")
    threads: int = Field(
        1, ge=1, le=MAX_THREADS, description="threads for one run's per-robot stages (sense, "
        "decide, track) of a compiled controller; move and grip stay in index order, and "
        "the results are identical for any number; more than the machine's cores count as "
        "its cores [default: 1; studies run one run per core instead]")


class Scenario(_Section):
    """A whole world. Defaults are the canonical task."""

    name: str = "canonical"
    arena: Arena = Arena()
    robots: Robots = Robots()
    time: Time = Time()
    pucks: Pucks = Pucks()
    sensors: Sensors = Sensors()
    gripper: Gripper = Gripper()
    tracking: Tracking = Tracking()
    clusters: Clusters = Clusters()
    goal: Goal | None = Field(None, description="a goal region, for navigation tasks [option]")
    obstacles: list[Obstacle] = Field([], max_length=MAX_OBSTACLES,
                                      description="circles and rectangles [option]")
    engine: Engine = Engine()

    @model_validator(mode="after")
    def _fits(self) -> Scenario:
        w, h = self.arena.width, self.arena.height
        R = self.robots.radius
        if 2 * R >= min(w, h):
            raise ValueError(f"robots.radius: {R} m does not fit the {w} x {h} m arena "
                             f"(needs < {min(w, h) / 2})")
        check_cost(self)
        g = self.gripper
        if g.mode == "beckers" and g.beckers_threshold > max(puck_count(self) + 1, 3):
            raise ValueError(f"gripper.beckers_threshold: {g.beckers_threshold} pucks can never "
                             f"gather in the scoop of a world with {puck_count(self)} pucks; "
                             f"valid: [2, {max(puck_count(self) + 1, 3)}]")
        r = self.pucks.radius
        pts = puck_layout_points(self)
        if pts is not None and len(pts):
            x, y = pts[:, 0], pts[:, 1]
            bad = np.flatnonzero((x < r) | (x > w - r) | (y < r) | (y > h - r))
            if bad.size:
                i = int(bad[0])
                raise ValueError(f"pucks: puck {i} at ({x[i]:.4g}, {y[i]:.4g}) lies outside the "
                                 f"arena (centres must be within [{r}, {w - r}] x [{r}, {h - r}])")
        if self.pucks.layout == "custom" and pts is not None and len(pts) > 1 and \
                not self.pucks.allow_overlap:
            pair = _overlapping_pair(pts, 2 * r)
            if pair is not None:
                i, j = pair
                raise ValueError(f"pucks.positions: pucks {i} and {j} overlap (centres "
                                 f"{math.dist(pts[i], pts[j]):.4g} m apart; they must be at "
                                 f"least one puck diameter, {2 * r} m, apart; or set "
                                 "pucks.allow_overlap = true)")
        g = self.gripper
        if g.scoop_width is not None and g.scoop_tolerance is not None:
            raise ValueError("gripper: give scoop_width or scoop_tolerance, not both "
                             "(scoop_width = 2 r (1 + scoop_tolerance))")
        width = g.scoop_width if g.scoop_width is not None else (
            2 * r * (1 + g.scoop_tolerance) if g.scoop_tolerance is not None else None)
        if width is not None and not 2 * r <= width <= 2 * R:
            name = "scoop_width" if g.scoop_width is not None else "scoop_tolerance"
            raise ValueError(f"gripper.{name}: an opening of {width:.4g} m must lie between "
                             f"one puck diameter ({2 * r:.4g} m) and the robot's diameter "
                             f"({2 * R:.4g} m)" + ("" if name == "scoop_width" else
                                                   f"; tolerance in [0, {R / r - 1:.4g}]"))
        period = self.time.control_period_s or self.time.dt
        if self.robots.omega_max * period >= math.pi:
            name = "time.control_period_s" if self.time.control_period_s else "time.dt"
            raise ValueError(f"robots.omega_max: {self.robots.omega_max} rad/s x {name} "
                             f"{period} s must be < pi (a control period turns less than "
                             "half a turn)")
        if self.robots.start_poses is not None:
            if len(self.robots.start_poses) != self.robots.count:
                raise ValueError(f"robots.start_poses: {len(self.robots.start_poses)} poses "
                                 f"given for robots.count = {self.robots.count}")
        if self.goal is not None and not (0 <= self.goal.x <= w and 0 <= self.goal.y <= h):
            raise ValueError(f"goal: ({self.goal.x}, {self.goal.y}) lies outside the arena "
                             f"[0, {w}] x [0, {h}]")
        return self


class Cost(NamedTuple):
    """What a run of a scenario costs at most: its steps, robot-steps and bytes held."""

    steps: int
    robot_steps: float
    memory_bytes: float


def puck_count(s: Scenario) -> int:
    """Pucks of the scenario's layout."""
    p = s.pucks
    if p.layout == "grid":
        return p.grid_rows * p.grid_cols
    if p.layout == "custom":
        return len(p.positions or [])
    return p.count


def estimate_cost(s: Scenario) -> Cost:
    """An upper bound of a run's steps and memory, computed from the scenario alone.

    Memory counts the robot and puck arrays (``swarm.state``), the puck grid (at
    most one cell per puck or ``PUCK_GRID_MIN_CELLS``, ``engine.puck_cell_capacity``
    slots each), the
    gripper slots (Beckers: threshold - 1 per robot) and every record (poses of
    all robots and pucks, one record per ``time.record_every_s`` plus the start).
    """
    n, p = s.robots.count, puck_count(s)
    steps = max(1, round(s.time.limit_s / s.time.dt))
    records = steps / max(1, round(s.time.record_every_s / s.time.dt)) + 2
    held = s.gripper.beckers_threshold - 1 if s.gripper.mode == "beckers" else 1
    robot_bytes = n * (8 * 32 + 8 * held)           # ~30 float64/int64 columns + slots
    puck_bytes = max(p, 1) * 8 * 12 + max(p, PUCK_GRID_MIN_CELLS) * 4 * \
        s.engine.puck_cell_capacity
    record_bytes = records * (n * 4 * 8 + p * (2 * 8 + 3 * 4))
    return Cost(int(steps), float(steps) * n, float(robot_bytes + puck_bytes + record_bytes))


def check_cost(s: Scenario) -> None:
    """Refuse, with one line, a scenario whose run would exceed the bounds of
    docs/models.md ("Limits"): ``MAX_STEPS``, ``MAX_ROBOT_STEPS``, ``MAX_MEMORY_BYTES``."""
    c = estimate_cost(s)
    w, h = s.arena.width, s.arena.height
    for what, count, radius in (("robots", s.robots.count, s.robots.radius),
                                ("pucks", puck_count(s), s.pucks.radius)):
        free = max(w - 2 * radius, 0.0) * max(h - 2 * radius, 0.0)
        cover = count * math.pi * radius ** 2 / free if free > 0 else math.inf
        if cover > MAX_PACKING and (what == "robots" or s.pucks.layout == "random"):
            raise ValueError(f"{what}.count: could not place {count} {what} of radius {radius} m "
                             f"without overlap: they would cover {cover:.3g} of the {w} x {h} m "
                             f"arena, more than discs can ({MAX_PACKING:.3f})")
    if c.robot_steps > MAX_ROBOT_STEPS:
        raise ValueError(f"run cost: {s.robots.count} robots x {c.steps} steps = "
                         f"{c.robot_steps:.3g} robot-steps exceed the limit of "
                         f"{MAX_ROBOT_STEPS:.3g}; lower robots.count or time.limit_s, or "
                         "raise time.dt")
    if c.memory_bytes > MAX_MEMORY_BYTES:
        raise ValueError(f"run cost: about {c.memory_bytes / 2 ** 30:.3g} GiB of memory "
                         f"exceeds the limit of {MAX_MEMORY_BYTES / 2 ** 30:.3g} GiB; lower "
                         "robots.count, the pucks, engine.puck_cell_capacity or "
                         "gripper.beckers_threshold, or raise time.record_every_s")


def _overlapping_pair(pts: np.ndarray, min_dist: float) -> tuple[int, int] | None:
    """The first pair of points closer than ``min_dist`` (a KD-tree: fast for many pucks)."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(pts).query_pairs(min_dist * (1 - 1e-12), output_type="ndarray")
    if len(pairs) == 0:
        return None
    i, j = sorted(map(tuple, pairs.tolist()))[0]
    return int(i), int(j)


def grid_spacing(s: Scenario) -> float:
    """Spacing of the grid layout: explicit, or side / (cols + 1) (side/8 for 7x7)."""
    if s.pucks.grid_spacing is not None:
        return s.pucks.grid_spacing
    return min(s.arena.width / (s.pucks.grid_cols + 1), s.arena.height / (s.pucks.grid_rows + 1))


def puck_layout_points(s: Scenario) -> np.ndarray | None:
    """Puck centres ``(p, 2)`` of the deterministic layouts (grid, custom); None for random."""
    p = s.pucks
    if p.layout == "custom":
        return np.array(p.positions or [], np.float64).reshape(-1, 2)
    if p.layout == "random":
        return None
    d = grid_spacing(s)
    if d < 2 * p.radius:
        raise ValueError(f"pucks.grid_spacing: {d:.4g} m makes pucks overlap "
                         f"(needs >= {2 * p.radius} m, one puck diameter)")
    x0 = s.arena.width / 2 - d * (p.grid_cols - 1) / 2
    y0 = s.arena.height / 2 - d * (p.grid_rows - 1) / 2
    yy, xx = np.mgrid[0:p.grid_rows, 0:p.grid_cols]
    return np.column_stack([x0 + xx.ravel() * d, y0 + yy.ravel() * d])


# ---- validation errors with key paths and suggestions -------------------------

def _fields_at(model: type[BaseModel], loc: tuple) -> list[str]:
    """Valid field names of the section a location points into."""
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part)
        if field is None:
            return []
        ann = field.annotation
        candidates = [a for a in getattr(ann, "__args__", (ann,)) if isinstance(a, type)]
        sub = [a for a in candidates if issubclass(a, BaseModel)]
        if not sub:
            inner = [a for a in getattr(ann, "__args__", ()) for a in getattr(a, "__args__", (a,))]
            sub = [a for a in inner if isinstance(a, type) and issubclass(a, BaseModel)]
        if not sub:
            return []
        model = sub[0]
    return list(model.model_fields)


def _format_errors(err: ValidationError) -> str:
    lines = []
    for e in err.errors():
        loc = tuple(e["loc"])
        path = ".".join(str(p) for p in loc) or "scenario"
        if e["type"] == "extra_forbidden":
            valid = _fields_at(Scenario, loc)
            close = difflib.get_close_matches(str(loc[-1]), valid, n=1)
            hint = f" (did you mean {'.'.join(str(p) for p in loc[:-1] + (close[0],))!r}?)" \
                if close else ""
            lines.append(f"{path}: unknown key{hint}; valid keys here: {', '.join(valid)}")
        else:
            msg = " ".join(e["msg"].removeprefix("Value error, ").split())
            got = ""
            if "input" in e and not isinstance(e["input"], dict):
                text = repr(e["input"])
                got = f" (got {text if len(text) <= 60 else text[:57] + '...'})"
            first = msg.split(":")[0].split(" ")[0]
            if loc and e["type"] == "value_error" and first in _fields_at(Scenario, loc + ("",)):
                lines.append(f"{path}.{msg}" + got)   # a section check naming its field
            else:
                lines.append((f"{path}: {msg}" if loc else msg) + got)
    return "invalid scenario: " + "; ".join(lines)


def build_scenario(data: dict[str, Any]) -> Scenario:
    """A validated ``Scenario`` from nested plain data; raises ``ScenarioError``."""
    try:
        return Scenario.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(_format_errors(err)) from None


def scenario_to_dict(s: Scenario) -> dict[str, Any]:
    """Plain nested data, without absent optional values (TOML has no null)."""
    return _drop_none(s.model_dump(mode="json"))


def _drop_none(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _drop_none(v) for k, v in x.items() if v is not None}
    if isinstance(x, list):
        return [_drop_none(v) for v in x]
    return x


def scenario_to_toml(s: Scenario) -> str:
    """The full scenario as TOML; ``scenario_from_toml`` loads it back unchanged."""
    return tomli_w.dumps(scenario_to_dict(s))


def _depth(x: Any) -> int:
    """Nesting depth of parsed TOML data (a table or an array counts one level)."""
    if isinstance(x, dict):
        return 1 + max((_depth(v) for v in x.values()), default=0)
    if isinstance(x, list):
        return 1 + max((_depth(v) for v in x), default=0)
    return 0


def _parse_toml(text: str, source: str) -> dict[str, Any]:
    """TOML text as data, or ``ScenarioError`` naming ``source`` (and the line, where known)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{source}: not valid TOML: {err}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: nested deeper than {MAX_TOML_DEPTH} levels "
                            "(tables and arrays)") from None
    if _depth(data) > MAX_TOML_DEPTH:
        raise ScenarioError(f"{source}: nested deeper than {MAX_TOML_DEPTH} levels "
                            "(tables and arrays)")
    return data


def scenario_from_toml(text: str, source: str = "scenario") -> Scenario:
    """A scenario from TOML text; errors name ``source`` (a file name)."""
    data = _parse_toml(text, source)
    if not data:
        raise ScenarioError(f"{source}: the scenario is empty (no keys); omit the file to "
                            "use the canonical task")
    try:
        return build_scenario(data)
    except ScenarioError as err:
        if source == "scenario":
            raise
        raise ScenarioError(f"{source}: {err}") from None


def read_scenario_text(path: str | Path) -> str:
    """A scenario file's text, or ``ScenarioError`` saying why it cannot be read."""
    path = Path(path)
    if path.is_dir():
        raise ScenarioError(f"{path}: is a directory, not a scenario file (.toml)")
    try:
        size = path.stat().st_size
        if size > MAX_TOML_BYTES:
            raise ScenarioError(f"{path}: {size} bytes; a scenario file holds at most "
                                f"{MAX_TOML_BYTES} bytes")
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except OSError as err:
        raise ScenarioError(f"{path}: cannot read the scenario file: {err.strerror}") from None
    try:
        return raw.decode("utf-8-sig")   # a byte-order mark (some editors write one) is fine
    except UnicodeDecodeError as err:
        line = raw[:err.start].count(b"\n") + 1
        raise ScenarioError(f"{path}: not a text (UTF-8) file: an invalid byte at line "
                            f"{line}") from None


def _parse_value(text: str) -> Any:
    try:
        return _parse_toml(f"v = {text}", "value")["v"]
    except ScenarioError as err:
        if "nested deeper" in str(err):
            raise ScenarioError(f"override value {text[:40]!r}: {err}") from None
        return text


def _set_path(data: dict[str, Any], path: str, value: Any) -> None:
    parts = path.split(".")
    node = data
    for part in parts[:-1]:
        nxt = node.get(part)
        if nxt is None:
            nxt = node[part] = {}
        if not isinstance(nxt, dict):
            raise ScenarioError(f"{path}: {part!r} is not a section")
        node = nxt
    node[parts[-1]] = value


def apply_overrides(s: Scenario, overrides: list[str] | None) -> Scenario:
    """``key.path=value`` overrides (TOML values; bare words are strings), validated."""
    if not overrides:
        return s
    data = scenario_to_dict(s)
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ScenarioError(f"override {item!r} must look like section.key=value")
        _set_path(data, key.strip(), _parse_value(value.strip()))
    return build_scenario(data)


def shipped_scenario_path(name: str) -> Path | None:
    """The TOML file of a scenario shipped with swarm (``swarm/scenarios/<name>.toml``)."""
    from importlib import resources

    p = resources.files("swarm") / "scenarios" / f"{name}.toml"
    return Path(str(p)) if p.is_file() else None


def load_scenario(path: str | Path | None = None, overrides: list[str] | None = None) -> Scenario:
    """A scenario from a TOML file, or by the name of a shipped one (``"beckers1994"``,
    ``"nav_u_trap"``, ...; defaults when ``path`` is None), then overrides."""
    if path is not None and not Path(path).exists() and Path(path).suffix == "":
        shipped = shipped_scenario_path(str(path))
        if shipped is None:
            raise ScenarioError(f"scenario {str(path)!r}: no such file, and no shipped "
                                "scenario of that name in swarm/scenarios/")
        path = shipped
    s = Scenario() if path is None else scenario_from_toml(read_scenario_text(path), str(path))
    return apply_overrides(s, overrides)


def canonical_scenario() -> Scenario:
    """The canonical task: 1.5 m arena, 2 robots, 49 pucks on a 7x7 grid."""
    return Scenario()


def constant_density_scenario(n_robots: int, base: Scenario | None = None) -> Scenario:
    """``n_robots`` robots with pucks and arena area scaled from ``base`` at the same density.

    The arena side and the grid's rows and columns grow with sqrt(n_robots / count):
    for 100 robots, a 10.6 m square with 49 x 49 pucks.
    """
    base = base or Scenario()
    k = n_robots / base.robots.count
    scale = math.sqrt(k)
    rows = max(1, round(base.pucks.grid_rows * scale))
    cols = max(1, round(base.pucks.grid_cols * scale))
    return apply_overrides(base, [
        f"name='density_{n_robots}'",
        f"arena.width={base.arena.width * scale!r}", f"arena.height={base.arena.height * scale!r}",
        f"robots.count={n_robots}", f"pucks.grid_rows={rows}", f"pucks.grid_cols={cols}",
    ])
