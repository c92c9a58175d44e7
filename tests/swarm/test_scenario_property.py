"""Property: any scenario data either loads and runs with the world's invariants holding,
or is refused with a one-line ``ScenarioError`` — never another exception.

The data are generated from the schema itself (every field of every section, by its
type and default), mostly plausible values with a share of hostile ones (NaN,
infinities, booleans, negatives, huge numbers, strings, unknown keys), so the test
follows the schema when fields are added or renamed.
"""

from __future__ import annotations

import math
import typing

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import swarm
from swarm.controller import CMD_SIZE, GRIP_PICK, MODE_HEADING, OBS_THETA
from swarm.kernels.collide import obstacle_clearance
from swarm.scenario import Scenario, ScenarioError, build_scenario

N_EXAMPLES = 500
N_STEPS = 4
EPS = 1e-9

HOSTILE = st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0, 1e300, -1e300, True,
                           False, "ten", [], {}, 10 ** 30])


def _bounds(field: typing.Any) -> tuple[float, float]:
    """The field's own valid range (its ge/gt/le/lt constraints)."""
    lo, hi = -math.inf, math.inf
    for m in field.metadata:
        lo = max(lo, getattr(m, "ge", None) if getattr(m, "ge", None) is not None else lo,
                 getattr(m, "gt", None) if getattr(m, "gt", None) is not None else lo)
        hi = min(hi, getattr(m, "le", None) if getattr(m, "le", None) is not None else hi,
                 getattr(m, "lt", None) if getattr(m, "lt", None) is not None else hi)
    return lo, hi


def _number_near(field: typing.Any, integer: bool) -> st.SearchStrategy:
    """Plausible values: within the field's range, up to 3x (floats: 10x) from its default."""
    default = field.default
    lo, hi = _bounds(field)
    base = abs(default) if default else 1.0
    if integer:
        a, b = max(int(math.ceil(lo)) if lo > -math.inf else 0, 0), int(base * 3)
        b = min(b, int(hi)) if hi < math.inf else b
        return st.integers(a, max(a, b))
    a, b = max(lo, base / 10), min(hi, base * 10)
    return st.floats(a, max(a, b), exclude_min=a == lo)


def _field_value(name: str, field: typing.Any, hostile: bool) -> st.SearchStrategy:
    """Values for one field: plausible ones, and with ``hostile`` some hostile ones too."""
    ann = field.annotation
    args = typing.get_args(ann)
    default = field.default
    if typing.get_origin(ann) is typing.Literal:
        good = st.sampled_from(args)
    elif ann is int or ann is float:
        good = _number_near(field, ann is int)
    elif float in args:                       # an optional float: absent or a value
        good = st.one_of(st.none(), st.floats(0.01, 2.0))
    elif name == "start_poses":
        pose = st.lists(st.floats(-0.5, 3.0), min_size=3, max_size=3)
        good = st.one_of(st.none(), st.lists(pose, max_size=4))
    elif name == "positions":
        xy = st.lists(st.floats(-0.2, 2.0), min_size=2, max_size=2)
        good = st.one_of(st.none(), st.lists(xy, max_size=12))
    else:
        good = st.just(default)
    return st.one_of(good, good, good, HOSTILE) if hostile else good


def _section(model: type, hostile: bool) -> st.SearchStrategy:
    """Data for one section: a random subset of its fields (hostile: and unknown keys)."""
    fields = {name: _field_value(name, f, hostile) for name, f in model.model_fields.items()}
    if hostile:
        fields["bogus_key"] = st.integers()
    return st.fixed_dictionaries({}, optional=fields)


def _obstacle(hostile: bool) -> st.SearchStrategy:
    angle = st.floats(-720, 720)
    if not hostile:   # every size given: the shape's own one is used
        return st.fixed_dictionaries(
            {"kind": st.sampled_from(["circle", "rect"]), "x": st.floats(0.0, 2.0),
             "y": st.floats(0.0, 2.0), "radius": st.floats(0.01, 0.2),
             "width": st.floats(0.01, 0.4), "height": st.floats(0.01, 0.4), "angle_deg": angle})
    return st.fixed_dictionaries(
        {"kind": st.sampled_from(["circle", "rect", "hexagon"] if hostile else
                                 ["circle", "rect"]),
         "x": st.floats(-0.5, 2.0), "y": st.floats(-0.5, 2.0)},
        optional={"radius": st.floats(0.01, 0.5), "width": st.floats(0.01, 0.8),
                  "height": st.floats(0.01, 0.8),
                  "angle_deg": (angle | HOSTILE) if hostile else angle})


SECTIONS = {name: f.annotation for name, f in Scenario.model_fields.items()
            if isinstance(f.annotation, type) and hasattr(f.annotation, "model_fields")}


def _scenario_data(hostile: bool) -> st.SearchStrategy:
    optional = {name: _section(model, hostile) for name, model in SECTIONS.items()}
    optional["obstacles"] = st.lists(_obstacle(hostile), max_size=3)
    radius = st.floats(0.01, 0.3)
    optional["goal"] = st.fixed_dictionaries(
        {"x": st.floats(-0.5, 2.0), "y": st.floats(-0.5, 2.0)},
        optional={"radius": (radius | HOSTILE) if hostile else radius})
    optional["name"] = (st.text(max_size=8) | HOSTILE) if hostile else st.text(max_size=8)
    return st.fixed_dictionaries({}, optional=optional)


def scenario_data() -> st.SearchStrategy:
    """Half plausible scenarios (most of them load and run), half with hostile values."""
    return st.one_of(_scenario_data(False), _scenario_data(True))


def _one_line(err: Exception) -> None:
    text = str(err)
    assert text and "\n" not in text, repr(text)


def _check_world(world: swarm.World) -> None:
    s, wp = world.scenario, world.wp
    xy, R = world.robots.xy, wp.robot_radius
    assert np.isfinite(xy).all() and np.isfinite(world.robots.theta).all()
    assert (xy >= R - EPS).all() and (xy[:, 0] <= wp.width - R + EPS).all() \
        and (xy[:, 1] <= wp.height - R + EPS).all()
    if len(xy) > 1:
        d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
        np.fill_diagonal(d, np.inf)
        assert d.min() >= 2 * R - EPS
    for x, y in xy:
        assert obstacle_clearance(x, y, world.obst.circles, world.obst.rects) >= R - EPS
    p = world.pucks
    assert np.isfinite(p.xy).all()
    floor = p.holder < 0
    r = wp.r_puck
    assert (p.xy[floor] >= r - 1e-6).all() and (p.xy[floor, 0] <= wp.width - r + 1e-6).all() \
        and (p.xy[floor, 1] <= wp.height - r + 1e-6).all()
    held = np.bincount(p.holder[~floor], minlength=s.robots.count)
    assert held.tolist() == world.robots.holding.tolist()


@settings(max_examples=N_EXAMPLES, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=scenario_data(), seed=st.integers(0, 2 ** 63 - 1))
def test_any_scenario_data_loads_and_runs_or_is_refused_on_one_line(data, seed):
    try:
        scenario = build_scenario(data)
        world = swarm.World(scenario, seed)
    except ScenarioError as err:
        _one_line(err)
        return
    n = scenario.robots.count
    p0 = world.pucks.xy.shape[0]
    cmd = np.zeros((n, CMD_SIZE))
    _check_world(world)
    for step in range(N_STEPS):
        obs = world.sense(step)
        assert np.isfinite(obs).all()
        cmd[:, 0] = MODE_HEADING
        cmd[:, 1] = obs[:, OBS_THETA] + 0.3 * (step % 3 - 1)     # roughly ahead, some turning
        cmd[:, 2] = scenario.robots.v_max
        cmd[:, 3] = GRIP_PICK if step % 2 == 0 else 0.0
        world.act(cmd)
        _check_world(world)
        assert world.pucks.xy.shape[0] == p0
