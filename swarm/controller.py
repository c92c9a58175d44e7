"""The contract between the engine and a controller.

Every control period (``time.control_period_s``, one integration step
``time.dt`` unless set) the engine fills one observation row per robot, calls
the controller's ``decide`` once per robot in index order, and reads one command
row back; the command is held over the period's integration steps (moves and the
swept scoop run at every step). Rows are flat ``float64`` arrays whose layout is fixed by the index
constants below, so a compiled controller can be handed to the compiled step
loop as a first-class function of one fixed signature (``DECIDE_SIG``): one
cached loop then serves every controller, plugins included.

A batch controller (``BatchController``) instead decides for every robot in
one call, ``decide_batch(obs, memory, params, seed, step, out)`` over the
``(n, OBS_SIZE)`` observation rows and ``(n, CMD_SIZE)`` command rows, with NumPy
or any array library; ``swarm.batch`` runs it between the compiled stages.

``decide(obs, memory, params, seed, robot, step, out)``

- ``obs``     (OBS_SIZE,)   what the robot senses (layout below), read only
- ``memory``  (n_memory,)   this robot's private state, read and written
- ``params``  (n_params,)   the controller's parameters as a flat array
- ``seed``    int           the run seed, for ``swarm.kernels.rng`` draws
- ``robot``   int           the robot index
- ``step``    int           the control step counter (time = step * obs[OBS_DT])
- ``out``     (CMD_SIZE,)   the command, written by the controller

Randomness must come from ``rng.uniform(seed, stream, robot, step, draw)``
with the controller's own stream id (built-ins 100-199, plugins >= 200).

Commands: ``out[CMD_MODE]`` is ``MODE_HEADING`` (track the absolute world
heading ``out[CMD_HEADING]`` at reference speed ``out[CMD_SPEED]`` with the
Kanayama law) or ``MODE_VELOCITY`` (apply ``out[CMD_V]``, ``out[CMD_OMEGA]``
directly; both are clipped to the robot's limits). ``out[CMD_GRIP]`` is
``GRIP_KEEP`` (do nothing), ``GRIP_PICK`` (scoop the first puck the gripper
meets during the period) or ``GRIP_DROP`` (put the held puck down at the gripper
point, where the robot is as it decides).
``out[CMD_SENSE]`` is the bit mask of the optional senses the robot needs at
the next step (``SENSE_BITS``); the engine fills it with every sense the
controller declares before each call, so a controller that never writes it
gets them every step, and one that knows it will not read a sense at the next
step may clear its bit to spare its cost (its slots then read 0).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numba import types

f8 = types.float64
i8 = types.int64

#: The one signature every compiled ``decide`` is compiled with.
DECIDE_SIG = types.void(f8[::1], f8[::1], f8[::1], i8, i8, i8, f8[::1])

# ---- observation layout -----------------------------------------------------
OBS_IR = 0               # 5 obstacle bits, sectors S1 (left, +72 deg) .. S5 (right, -72 deg)
OBS_CONC = 5             # 5 puck-concentration readings C_i (sum 1, or all 0)
OBS_HOLDING = 10         # number of pucks held (0 or 1; up to threshold-1 in Beckers mode)
OBS_PUCK_AHEAD = 11      # number of floor pucks ahead of the gripper
OBS_CLUSTER_AHEAD = 12   # floor pucks within one cluster gap of the nearest puck ahead
OBS_X = 13               # m
OBS_Y = 14               # m
OBS_THETA = 15           # rad, world heading in (-pi, pi]
OBS_V = 16               # m/s, last applied linear velocity
OBS_OMEGA = 17           # rad/s, last applied angular velocity
OBS_TIME = 18            # s
OBS_HAS_GOAL = 19        # 1 where the scenario has a goal point, else 0
OBS_GOAL_BEARING = 20    # rad, goal bearing relative to heading, in (-pi, pi]
OBS_GOAL_DISTANCE = 21   # m, distance to the goal (0 without a goal)
OBS_BLOCKED = 22         # 1 if a move of the last control period was clipped by a collision
OBS_GRIP_EVENT = 23      # 1 if the scoop released its pucks by itself in the last period (Beckers)
OBS_DT = 24              # s, the control period (time between two decides)
OBS_V_MAX = 25           # m/s
OBS_OMEGA_MAX = 26       # rad/s
OBS_SECTOR_HALF = 27     # rad, half-width of one sensor sector
OBS_GRIP_MODE = 28       # 0: the gripper obeys commands (Tsankova); 1: Beckers' threshold scoop
OBS_CONC_BEARING = 29    # 5 bearings (rad, relative to the heading) of the centroid of the
#                          pucks each C_i counts, S1 .. S5; 0 where a sector is empty
OBS_CONC_DISTANCE = 34   # 5 distances (m) from the robot's centre to those centroids; 0 if empty
OBS_SIZE = 39

N_SECTORS = 5

#: Sector centres relative to the heading, S1 .. S5 (rad).
SECTOR_CENTRES = tuple(math.radians(a) for a in (72.0, 36.0, 0.0, -36.0, -72.0))

# ---- optional senses ----------------------------------------------------------
#: The whole-arena puck-concentration detectors (``OBS_CONC``, and the bearing and distance
#: of the centroid of the pucks each sector counts, ``OBS_CONC_BEARING``,
#: ``OBS_CONC_DISTANCE``): the one sense whose cost grows with the number of pucks
#: (docs/engine.md, "Senses").
SENSE_CONCENTRATION = "concentration"
#: The floor pucks within one cluster gap of the nearest puck ahead (``OBS_CLUSTER_AHEAD``):
#: a second grid query, around that puck, at every step a puck is ahead.
SENSE_CLUSTER_AHEAD = "cluster_ahead"
#: Senses the engine computes only for controllers that declare them in ``senses``;
#: the slots of an undeclared sense read 0. Every other slot is always filled.
OPTIONAL_SENSES = frozenset({SENSE_CONCENTRATION, SENSE_CLUSTER_AHEAD})
#: Each optional sense's bit in ``out[CMD_SENSE]``.
SENSE_BITS = {SENSE_CONCENTRATION: 1, SENSE_CLUSTER_AHEAD: 2}
SENSE_BIT_CONCENTRATION = SENSE_BITS[SENSE_CONCENTRATION]
SENSE_BIT_CLUSTER_AHEAD = SENSE_BITS[SENSE_CLUSTER_AHEAD]
#: The mask of every optional sense: a valid ``out[CMD_SENSE]`` is a whole number in
#: [0, SENSE_ALL].
SENSE_ALL = sum(SENSE_BITS.values())
#: Each optional sense's observation slots: what reads 0 when it is not computed.
SENSE_SLOTS = {
    SENSE_CONCENTRATION: tuple(range(OBS_CONC, OBS_CONC + N_SECTORS))
    + tuple(range(OBS_CONC_BEARING, OBS_CONC_BEARING + N_SECTORS))
    + tuple(range(OBS_CONC_DISTANCE, OBS_CONC_DISTANCE + N_SECTORS)),
    SENSE_CLUSTER_AHEAD: (OBS_CLUSTER_AHEAD,),
}


def sense_mask(senses: frozenset) -> float:
    """The ``out[CMD_SENSE]`` value that requests every sense in ``senses``."""
    return float(sum(SENSE_BITS[name] for name in senses))


def check_senses(name: str, senses: Any) -> frozenset:
    """``senses`` as a frozenset, or ValueError naming the controller and the valid names."""
    try:
        if isinstance(senses, str):
            raise TypeError(senses)   # a bare name would read as a set of letters
        given = frozenset(senses)
    except TypeError:
        raise ValueError(f"controller {name!r}: senses = {senses!r}: must be a set of "
                         f"names from {sorted(OPTIONAL_SENSES)}") from None
    unknown = sorted(str(u) for u in given - OPTIONAL_SENSES)
    if unknown:
        raise ValueError(f"controller {name!r}: unknown sense(s) {', '.join(unknown)}; "
                         f"valid: {', '.join(sorted(OPTIONAL_SENSES))}")
    return given


# ---- command layout ---------------------------------------------------------
CMD_MODE = 0
CMD_HEADING = 1          # MODE_HEADING: absolute world heading (rad)
CMD_SPEED = 2            # MODE_HEADING: reference speed v_r (m/s)
CMD_V = 1                # MODE_VELOCITY: linear velocity (m/s)
CMD_OMEGA = 2            # MODE_VELOCITY: angular velocity (rad/s)
CMD_GRIP = 3
CMD_SENSE = 4            # bit mask of the optional senses needed at the next step
CMD_SIZE = 5

MODE_HEADING = 0.0
MODE_VELOCITY = 1.0
GRIP_KEEP = 0.0
GRIP_PICK = 1.0
GRIP_DROP = 2.0


def params_to_array(params: NamedTuple) -> np.ndarray:
    """A controller's ``Params`` as the flat float64 array ``decide`` reads."""
    return np.ascontiguousarray([float(v) for v in params], dtype=np.float64)


def field_index(params_type: type, name: str) -> int:
    """Index of a ``Params`` field in the flat array (a compile-time constant)."""
    return params_type._fields.index(name)


@dataclass(frozen=True)
class Controller:
    """A compiled controller: what the registry returns and the engine runs.

    ``decide`` is an ``@njit(DECIDE_SIG)`` function; ``init_memory(params,
    n_robots)`` returns the C-contiguous ``(n_robots, n_memory)`` float64
    initial state; ``validate(params)`` raises ``ValueError`` naming a bad
    field and its valid range. ``senses`` names the optional senses
    (``OPTIONAL_SENSES``) ``decide`` reads; the default is all of them, and a
    controller that leaves one out is spared its cost (``check_controller``
    verifies that it really does not read it).
    """

    name: str
    description: str
    Params: type
    init_memory: Callable[[Any, int], np.ndarray]
    decide: Any
    validate: Callable[[Any], None] = field(default=lambda params: None)
    compiled: bool = True
    senses: frozenset = OPTIONAL_SENSES

    def __post_init__(self) -> None:
        object.__setattr__(self, "senses", check_senses(self.name, self.senses))

    def make_params(self, **overrides: Any) -> Any:
        """Default parameters with ``overrides``, validated."""
        unknown = sorted(set(overrides) - set(self.Params._fields))
        if unknown:
            import difflib

            hints = [difflib.get_close_matches(u, self.Params._fields, n=1) for u in unknown]
            msg = ", ".join(
                f"{u!r}" + (f" (did you mean {h[0]!r}?)" if h else "")
                for u, h in zip(unknown, hints, strict=True)
            )
            raise ValueError(f"controller {self.name!r}: unknown parameter {msg}; "
                             f"valid: {', '.join(self.Params._fields)}")
        params = self.Params(**overrides)
        self.validate(params)
        return params


class _ControllerInPython:
    """What every controller written in Python shares: one row of memory per robot, no
    parameter checks, and parameters made as ``Controller`` makes them."""

    description: str = ""
    Params: type = NamedTuple("NoParams", [])
    compiled = False
    senses: frozenset = OPTIONAL_SENSES   # optional senses the controller reads

    def init_memory(self, params: Any, n_robots: int) -> np.ndarray:
        return np.zeros((n_robots, 1))

    def validate(self, params: Any) -> None:
        return None

    def make_params(self, **overrides: Any) -> Any:
        return Controller.make_params(self, **overrides)  # type: ignore[arg-type]


class PythonController(_ControllerInPython):
    """Base for a controller written in plain Python.

    Subclass it, set ``name``, ``description`` and ``Params``, and implement
    ``decide`` with the same arguments as the compiled form. The engine runs it
    through the Python driver, which calls the same compiled kernels for every
    other stage of the step, so a Python controller and its compiled twin give
    identical runs.
    """

    name: str = "python"

    def decide(self, obs, memory, params, seed, robot, step, out) -> None:  # noqa: ANN001
        raise NotImplementedError


class BatchController(_ControllerInPython):
    """Base for a controller that decides for every robot at once (NumPy, JAX, ...).

    Subclass it, set ``name``, ``description`` and ``Params``, and implement
    ``decide_batch(obs, memory, params, seed, step, out)``: ``obs`` (n, OBS_SIZE)
    read only, ``memory`` (n, n_memory) yours, ``params`` the flat parameter array,
    ``out`` (n, CMD_SIZE) pre-filled with NaN and ``out[:, CMD_SENSE]`` with the
    declared senses; write every robot's command row in place. The engine calls it
    once per step between compiled stages (``swarm.batch``). Random draws:
    ``swarm.kernels.rng.uniform_array`` (the counter-based RNG over arrays, equal
    to the compiled ``rng.uniform`` element for element).
    """

    name: str = "batch"
    batch = True

    def decide_batch(self, obs: np.ndarray, memory: np.ndarray, params: np.ndarray,
                     seed: int, step: int, out: np.ndarray) -> None:
        raise NotImplementedError


def is_batch(ctrl: Any) -> bool:
    """Whether ``ctrl`` is a batch controller (it has ``decide_batch`` and says so)."""
    return bool(getattr(ctrl, "batch", False)) and hasattr(ctrl, "decide_batch")


def check_controller(ctrl: Any, n_robots: int = 3, n_steps: int = 200, seed: int = 7) -> None:
    """Conformance checks a plugin author runs (shapes, finiteness, determinism).

    Feeds ``decide`` synthetic observations and checks that ``out`` is fully
    written with finite values, a valid mode and grip command, that memory keeps
    its shape and stays finite, and that two passes with the same seed agree
    bit for bit, and that its commands do not change when an optional sense
    reads 0 wherever the engine would not compute it (left out of ``senses``, or
    not requested by the robot's previous ``out[CMD_SENSE]``). Before all that, a
    compiled ``decide`` recompiled with numba's bounds checking runs in a short
    live episode (``check_bounds``). Raises ``AssertionError`` with what is wrong.
    """
    from swarm.kernels import rng

    # first, with bounds checking: a write past ``out`` must be caught before the
    # unchecked passes below could corrupt memory with it
    check_bounds(ctrl, n_robots=n_robots, n_steps=min(n_steps, 100), seed=seed)
    params = ctrl.make_params()
    p = params_to_array(params)

    senses = check_senses(ctrl.name, getattr(ctrl, "senses", OPTIONAL_SENSES))
    declared = sense_mask(senses)

    def decide_rows(obs, memory, p, seed, step, out) -> None:  # noqa: ANN001
        """Every robot's decision of one step: one ``decide_batch``, or ``decide`` robot
        by robot in index order (each reads only its own rows)."""
        if is_batch(ctrl):
            ctrl.decide_batch(obs, memory, p, seed, step, out)
            return
        for r in range(obs.shape[0]):
            ctrl.decide(obs[r], memory[r], p, seed, r, step, out[r])

    def one_pass(honoured: str | None) -> tuple[np.ndarray, np.ndarray]:
        """Every step's commands and the final memory; with ``honoured`` a sense's name,
        its slots read 0 whenever the engine would not compute it (not declared, or not
        requested by the robot's previous command)."""
        memory = np.ascontiguousarray(ctrl.init_memory(params, n_robots), dtype=np.float64)
        if memory.ndim != 2 or memory.shape[0] != n_robots:
            raise AssertionError(f"{ctrl.name}: init_memory must return (n_robots, n_memory), "
                                 f"got shape {memory.shape}")
        outs = np.empty((n_steps, n_robots, CMD_SIZE))
        obs = np.zeros((n_robots, OBS_SIZE))
        cmds = np.empty((n_robots, CMD_SIZE))
        wanted = np.full(n_robots, declared)   # step 0: every declared sense
        bit = SENSE_BITS.get(honoured, 0)
        slots = list(SENSE_SLOTS.get(honoured, ()))
        for step in range(n_steps):
            for r in range(n_robots):
                _synthetic_obs(obs[r], seed, r, step, rng)
                if bit and not int(declared) & int(wanted[r]) & bit:
                    obs[r, slots] = 0.0
            cmds[:] = np.nan
            cmds[:, CMD_SENSE] = declared   # as the engine does before every call
            decide_rows(obs, memory, p, seed, step, cmds)
            for r in range(n_robots):
                out = cmds[r]
                if not np.all(np.isfinite(out)):
                    raise AssertionError(f"{ctrl.name}: out not finite at robot {r}, step {step}: "
                                         f"{out.tolist()}")
                if out[CMD_MODE] not in (MODE_HEADING, MODE_VELOCITY):
                    raise AssertionError(f"{ctrl.name}: out[CMD_MODE]={out[CMD_MODE]} is not "
                                         "MODE_HEADING or MODE_VELOCITY")
                if out[CMD_GRIP] not in (GRIP_KEEP, GRIP_PICK, GRIP_DROP):
                    raise AssertionError(f"{ctrl.name}: out[CMD_GRIP]={out[CMD_GRIP]} is not "
                                         "GRIP_KEEP, GRIP_PICK or GRIP_DROP")
                if out[CMD_SENSE] not in range(SENSE_ALL + 1):
                    raise AssertionError(f"{ctrl.name}: out[CMD_SENSE]={out[CMD_SENSE]} is not a "
                                         f"mask of SENSE_BITS (a whole number in [0, {SENSE_ALL}])")
                wanted[r] = out[CMD_SENSE]
            outs[step] = cmds
            if not np.all(np.isfinite(memory)):
                raise AssertionError(f"{ctrl.name}: memory not finite after step {step}")
        return outs, memory

    a, ma = one_pass(None)
    b, mb = one_pass(None)
    if not (np.array_equal(a, b) and np.array_equal(ma, mb)):
        raise AssertionError(f"{ctrl.name}: two passes with the same seed differ")
    for name in sorted(OPTIONAL_SENSES):
        c, mc = one_pass(name)
        if not (np.array_equal(a, c) and np.array_equal(ma, mc)):
            why = ("which its senses leave out (the engine would not compute it); add it to "
                   "senses") if name not in senses else \
                ("at a step its previous command did not request it for (out[CMD_SENSE]); "
                 "keep its bit set when the next step may read it")
            raise AssertionError(f"{ctrl.name}: {'decide_batch' if is_batch(ctrl) else 'decide'} "
                                 f"reads {name}, {why}")


def bounds_checked_decide(ctrl: Any) -> Any:
    """``ctrl.decide`` recompiled with numba's bounds checking (an index past an array,
    e.g. a write past the command row, raises ``IndexError`` instead of corrupting
    memory); None for a Python controller (Python checks every index itself). The
    helpers it calls keep their own compilation; set ``NUMBA_BOUNDSCHECK=1`` before
    starting Python to check those too."""
    py_func = getattr(getattr(ctrl, "decide", None), "py_func", None)
    if not getattr(ctrl, "compiled", True) or py_func is None:
        return None
    from numba import njit

    return njit(DECIDE_SIG, boundscheck=True)(py_func)


def check_bounds(ctrl: Any, n_robots: int = 3, n_steps: int = 100, seed: int = 7) -> None:
    """Run the controller's bounds-checked ``decide`` in a short live episode of the
    canonical task (observations from the engine's own sensing, commands applied by its
    own stages); ``AssertionError`` naming robot and step on an out-of-bounds index."""
    decide = bounds_checked_decide(ctrl)
    if decide is None:
        return
    from swarm.run import World
    from swarm.scenario import Scenario, apply_overrides

    params = ctrl.make_params()
    p = params_to_array(params)
    scen = apply_overrides(Scenario(), [f"robots.count={n_robots}"])
    world = World(scen, seed, check_senses(ctrl.name, getattr(ctrl, "senses", OPTIONAL_SENSES)))
    memory = np.array(ctrl.init_memory(params, n_robots), dtype=np.float64, order="C")
    cmd = np.empty((n_robots, CMD_SIZE))
    for step in range(n_steps):
        obs = world.sense(step)
        for r in range(n_robots):
            cmd[r] = np.nan
            cmd[r, CMD_SENSE] = world.wp.sense_mask
            try:
                decide(obs[r], memory[r], p, seed, r, step, cmd[r])
            except IndexError as exc:
                raise AssertionError(f"{ctrl.name}: decide indexes past an array at robot "
                                     f"{r}, step {step} (numba bounds check: {exc}); in a "
                                     "run this corrupts memory") from exc
        if not np.all(np.isfinite(cmd)):
            return   # an invalid command: the checks above report it; nothing to apply
        world.act(cmd)


def _synthetic_obs(obs: np.ndarray, seed: int, robot: int, step: int, rng: Any) -> None:
    """A plausible random observation for the conformance check."""
    u = [rng.uniform(seed, 250, robot, step, k) for k in range(26)]
    obs[:] = 0.0
    for i in range(N_SECTORS):
        obs[OBS_IR + i] = 1.0 if u[i] < 0.15 else 0.0
    c = np.array(u[5:10])
    obs[OBS_CONC:OBS_CONC + N_SECTORS] = c / c.sum()
    for i in range(N_SECTORS):   # a bearing inside each sector (half-width 18 deg)
        obs[OBS_CONC_BEARING + i] = SECTOR_CENTRES[i] + math.radians(18.0) * (2.0 * u[16 + i] - 1.0)
        obs[OBS_CONC_DISTANCE + i] = 0.05 + 1.0 * u[21 + i]
    obs[OBS_HOLDING] = 1.0 if u[10] < 0.5 else 0.0
    obs[OBS_PUCK_AHEAD] = float(int(u[11] * 3))
    obs[OBS_CLUSTER_AHEAD] = obs[OBS_PUCK_AHEAD] * (1 + int(u[12] * 5))
    obs[OBS_X], obs[OBS_Y] = 0.75 + 0.5 * (u[13] - 0.5), 0.75
    obs[OBS_THETA] = math.pi * (2 * u[14] - 1)
    obs[OBS_TIME] = step * 0.1
    if robot == 0:   # robot 0 navigates to a goal, the others forage
        obs[OBS_HAS_GOAL] = 1.0
        obs[OBS_GOAL_BEARING] = math.pi * (2 * u[15] - 1)
        obs[OBS_GOAL_DISTANCE] = 0.5
    obs[OBS_BLOCKED] = 1.0 if u[0] < 0.05 else 0.0
    obs[OBS_DT] = 0.1
    obs[OBS_V_MAX] = 0.1
    obs[OBS_OMEGA_MAX] = 2.0
    obs[OBS_SECTOR_HALF] = math.radians(18.0)
    obs[OBS_GRIP_MODE] = 1.0 if u[1] < 0.2 else 0.0
