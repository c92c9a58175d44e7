"""The foraging world stepped one command batch at a time: what the environments wrap.

``ForagingSim`` owns a ``swarm.World`` and its ``BatchStepper``: ``obs`` holds every
robot's observation row of the current step, ``step(cmd)`` applies one command row
per robot (check, track, move, grip, all compiled) and senses the next step. The
action formats, the observation bounds and the rewards of docs/envs.md are defined
here, with NumPy only, so that ``swarm`` never imports an RL library.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from swarm.batch import BatchStepper
from swarm.controller import (
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_OMEGA,
    CMD_SPEED,
    CMD_V,
    MODE_HEADING,
    MODE_VELOCITY,
    OBS_BLOCKED,
    OBS_CLUSTER_AHEAD,
    OBS_CONC,
    OBS_CONC_BEARING,
    OBS_CONC_DISTANCE,
    OBS_DT,
    OBS_GOAL_BEARING,
    OBS_GOAL_DISTANCE,
    OBS_GRIP_EVENT,
    OBS_GRIP_MODE,
    OBS_HAS_GOAL,
    OBS_HOLDING,
    OBS_IR,
    OBS_OMEGA,
    OBS_OMEGA_MAX,
    OBS_PUCK_AHEAD,
    OBS_SECTOR_HALF,
    OBS_SIZE,
    OBS_THETA,
    OBS_TIME,
    OBS_V,
    OBS_V_MAX,
    OBS_X,
    OBS_Y,
    OPTIONAL_SENSES,
)
from swarm.params import MODE_BECKERS
from swarm.run import ControllerError, World
from swarm.scenario import Scenario
from swarm.step import FAULT_MESSAGES, STATUS_FAULT, STATUS_GOAL

#: Action formats (docs/envs.md): one row per robot, the grip last (rounded to 0 keep,
#: 1 pick, 2 drop). "velocity": (v, omega); "heading": (world heading, speed);
#: "command": (mode, slot 1, slot 2) as the engine's command row (MODE_HEADING: heading,
#: speed; MODE_VELOCITY: v, omega), what a built-in controller writes.
ACTION_MODES = ("velocity", "heading", "command")

#: Rewards (docs/envs.md), each per step.
REWARDS = ("largest_cluster", "clusters_merged", "towards_largest")


def observation_bounds(wp: Any, n_pucks: int, width: float, height: float, max_steps: int
                       ) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of every observation slot (docs/envs.md): what a robot can sense in
    this world within ``max_steps`` steps; the constant slots (dt, limits, sector width,
    grip mode) have low = high."""
    lo = np.zeros(OBS_SIZE)
    hi = np.zeros(OBS_SIZE)
    diag = math.hypot(width, height)
    many = float(max(n_pucks, 1))

    def put(slot: int, a: float, b: float, k: int = 1) -> None:
        lo[slot:slot + k] = a
        hi[slot:slot + k] = b

    put(OBS_IR, 0.0, 1.0, 5)
    put(OBS_CONC, 0.0, 1.0, 5)
    put(OBS_CONC_BEARING, -math.pi, math.pi, 5)
    put(OBS_CONC_DISTANCE, 0.0, diag, 5)
    put(OBS_HOLDING, 0.0, float(wp.capacity))
    put(OBS_PUCK_AHEAD, 0.0, many)
    put(OBS_CLUSTER_AHEAD, 0.0, many)
    put(OBS_X, 0.0, width)
    put(OBS_Y, 0.0, height)
    put(OBS_THETA, -math.pi, math.pi)
    put(OBS_V, -wp.v_max, wp.v_max)
    put(OBS_OMEGA, -wp.omega_max, wp.omega_max)
    put(OBS_TIME, 0.0, max_steps * wp.control_dt)
    put(OBS_HAS_GOAL, 0.0, 1.0)
    put(OBS_GOAL_BEARING, -math.pi, math.pi)
    put(OBS_GOAL_DISTANCE, 0.0, diag)
    put(OBS_BLOCKED, 0.0, 1.0)
    put(OBS_GRIP_EVENT, 0.0, 1.0)
    for slot, value in ((OBS_DT, wp.control_dt), (OBS_V_MAX, wp.v_max),
                        (OBS_OMEGA_MAX, wp.omega_max), (OBS_SECTOR_HALF, wp.sector_half),
                        (OBS_GRIP_MODE, 1.0 if wp.gripper_mode == MODE_BECKERS else 0.0)):
        put(slot, value, value)
    return lo, hi


def action_bounds(mode: str, wp: Any) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of one robot's action row in ``mode`` (``ACTION_MODES``)."""
    if mode == "velocity":
        return np.array([-wp.v_max, -wp.omega_max, 0.0]), np.array([wp.v_max, wp.omega_max, 2.0])
    if mode == "heading":
        return np.array([-math.pi, 0.0, 0.0]), np.array([math.pi, wp.v_max, 2.0])
    if mode == "command":
        return (np.array([0.0, -math.pi, -wp.omega_max, 0.0]),
                np.array([1.0, math.pi, wp.omega_max, 2.0]))
    raise ValueError(f"action_mode: {mode!r} is not one of {', '.join(ACTION_MODES)}")


class ActionDecoder:
    """Action rows of one action mode (``ACTION_MODES``) as the engine's command rows:
    clipped into the action box (its bounds computed once), the grip rounded to the
    nearest command, in "command" mode the mode rounded to 0 or 1 and each slot then
    clipped to that mode's limits. A non-finite action, or a row of another length, is
    refused with the robot named."""

    def __init__(self, mode: str, wp: Any) -> None:
        self.mode = mode
        self.low, self.high = action_bounds(mode, wp)
        self.width = self.low.shape[0]
        self.v_max = float(wp.v_max)

    def __call__(self, actions: Any, out: np.ndarray, first_robot: int = 0) -> None:
        """Write ``out (n, CMD_SIZE)`` for ``actions``, n rows of ``width`` numbers (an
        array, or a list of one row per robot), whose row 0 is robot ``first_robot``'s
        (the name an error gives)."""
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError) as exc:   # ragged, or not numbers
            raise ValueError(f"actions: {self.width} numbers a robot in {self.mode} mode: "
                             f"{exc}") from exc
        if a.shape != (out.shape[0], self.width):
            raise ValueError(f"actions: shape {a.shape}, expected ({out.shape[0]}, {self.width})"
                             f": {self.width} numbers a robot in {self.mode} mode")
        finite = np.isfinite(a)
        if not finite.all():
            robot = first_robot + int(np.argwhere(~finite)[0, 0])
            raise ValueError(f"action of robot {robot} is not finite: "
                             f"{a[robot - first_robot].tolist()}")
        a = np.minimum(np.maximum(a, self.low), self.high)   # np.clip, without its wrapper
        out[:, CMD_GRIP] = np.rint(a[:, -1])
        if self.mode == "velocity":
            out[:, CMD_MODE] = MODE_VELOCITY
            out[:, CMD_V] = a[:, 0]
            out[:, CMD_OMEGA] = a[:, 1]
        elif self.mode == "heading":
            out[:, CMD_MODE] = MODE_HEADING
            out[:, CMD_HEADING] = a[:, 0]
            out[:, CMD_SPEED] = a[:, 1]
        else:
            velocity = np.rint(a[:, 0]) == MODE_VELOCITY
            out[:, CMD_MODE] = np.where(velocity, MODE_VELOCITY, MODE_HEADING)
            out[:, 1] = np.where(velocity, np.clip(a[:, 1], -self.v_max, self.v_max), a[:, 1])
            out[:, 2] = np.where(velocity, a[:, 2], np.clip(a[:, 2], 0.0, self.v_max))


class ForagingSim:
    """One episode of the foraging world, stepped by command batches (docs/envs.md)."""

    def __init__(self, scenario: Scenario, seed: int,
                 senses: frozenset = OPTIONAL_SENSES) -> None:
        self.world = World(scenario, seed, senses)
        self.stepper = BatchStepper(self.world)
        self.n = self.world.robots.xy.shape[0]
        self.n_pucks = self.world.pucks.xy.shape[0]
        self.step_count = 0
        self.goal_reached = False
        self.stepper.prepare(0)
        self.measure()

    @property
    def obs(self) -> np.ndarray:
        """Every robot's observation row of the current step (the engine's buffer)."""
        return self.world.scratch.obs

    @property
    def cmd(self) -> np.ndarray:
        """The command rows of the current step, pre-filled with NaN (write them, then
        call ``step``)."""
        return self.world.scratch.cmd

    def measure(self) -> None:
        """Clusters now: count, largest size and its centroid, pucks held."""
        w = self.world
        self.n_clusters = w.label() if self.n_pucks else 0
        self.n_held = int(w.robots.holding.sum())
        if self.n_clusters:
            k = int(np.argmax(w.sizes[:self.n_clusters]))
            self.largest = int(w.sizes[k])
            self.largest_xy = w.centroids[k].copy()
        else:
            self.largest, self.largest_xy = 0, np.zeros(2)

    @property
    def gathered(self) -> bool:
        """All pucks in one cluster and none held (held ones lie on the floor in Beckers
        mode): ``swarm.run``'s end condition."""
        beckers = self.world.wp.gripper_mode == MODE_BECKERS
        return self.n_pucks > 0 and self.n_clusters == 1 and (self.n_held == 0 or beckers)

    def step(self) -> None:
        """Apply ``cmd`` (every row written; ``CMD_SENSE`` may be left as pre-filled) and
        sense the next step. A command the engine refuses raises ``ControllerError``
        naming the robot and the step."""
        w = self.world
        status = w.scratch.status
        at = self.step_count
        if self.goal_reached:
            raise RuntimeError("the goal was reached: reset the episode before stepping on")
        per = int(w.wp.control_steps)
        for step in range(at * per, (at + 1) * per):   # one control period
            self.stepper.finish(step, True)
            if status[0] == STATUS_FAULT:
                robot, code = int(status[1]), int(status[2])
                row = w.scratch.cmd[robot].tolist()
                status[0] = 0
                raise ControllerError(f"robot {robot}, step {at}: the command "
                                      f"{FAULT_MESSAGES[code]}: {row}")
            if w.pgrid.shape[2] != 0:
                w.rebuild_puck_grid()
                if (step + 1) % per == 0 and status[0] != STATUS_GOAL:
                    self.stepper.prepare(step + 1)
            if status[0] == STATUS_GOAL:
                self.goal_reached = True
                break
        self.step_count += 1
        self.measure()


class Rewards:
    """Per-step rewards of one option (``REWARDS``), per robot or shared (docs/envs.md).

    - ``largest_cluster``: the change of the largest cluster's size (pucks);
    - ``clusters_merged``: how many clusters fewer than at the step before;
    - ``towards_largest``: metres by which the pucks a robot holds came nearer to the
      centroid of the largest cluster of the step before (a puck of that cluster
      does not count).

    Shared (the default): every robot gets the team's reward (the sum over robots for
    ``towards_largest``). Per robot: ``towards_largest`` is each robot's own; a cluster
    reward is split equally among the robots that picked up or put down a puck in the
    step (0 for the others; all share it when none did).
    """

    def __init__(self, kind: str, shared: bool) -> None:
        if kind not in REWARDS:
            raise ValueError(f"reward: {kind!r} is not one of {', '.join(REWARDS)}")
        self.kind, self.shared = kind, bool(shared)

    def before(self, sim: ForagingSim) -> None:
        """Remember what the step's reward is measured against."""
        w = sim.world
        self.largest, self.clusters = sim.largest, sim.n_clusters
        self.holding = w.robots.holding.copy()
        if self.kind == "towards_largest":
            self.target = sim.largest_xy.copy()
            self.in_largest = self._largest_members(sim)
            self.held = w.robots.held.copy()
            self.dist = self._held_distances(sim)

    def _largest_members(self, sim: ForagingSim) -> np.ndarray:
        w = sim.world
        if not sim.n_clusters:
            return np.zeros(sim.n_pucks, bool)
        k = int(np.argmax(w.sizes[:sim.n_clusters]))
        return w.labels == k

    def _held_distances(self, sim: ForagingSim) -> np.ndarray:
        """(n, capacity) distances of each robot's held pucks to the target (NaN: none)."""
        w = sim.world
        held = w.robots.held
        d = np.full(held.shape, np.nan)
        ok = held >= 0
        if ok.any():
            xy = w.pucks.xy[held[ok]]
            d[ok] = np.hypot(xy[:, 0] - self.target[0], xy[:, 1] - self.target[1])
            d[ok] = np.where(self.in_largest[held[ok]], np.nan, d[ok])
        return d

    def after(self, sim: ForagingSim) -> np.ndarray:
        """The reward of every robot for the step just taken, (n,) float64."""
        n = sim.n
        if self.kind == "towards_largest":
            now = self._held_distances(sim)
            now[sim.world.robots.held != self.held] = np.nan   # a slot's puck changed
            gain = np.nan_to_num(self.dist - now, nan=0.0).sum(axis=1)
            return np.full(n, gain.sum()) if self.shared else gain
        team = float(sim.largest - self.largest) if self.kind == "largest_cluster" \
            else float(self.clusters - sim.n_clusters)
        if self.shared:
            return np.full(n, team)
        acted = sim.world.robots.holding != self.holding
        k = int(acted.sum())
        if k == 0:
            return np.full(n, team / n)
        return np.where(acted, team / k, 0.0)

