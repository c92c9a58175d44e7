"""Kernel parameters: the ``NamedTuple`` every stage kernel reads.

Numba accepts ``NamedTuple`` and rejects dataclasses, so the validated
``Scenario`` is flattened here into ``WorldParams``. All fields are floats
(mode flags included) so the numba type of a ``WorldParams`` never depends on
the values, and the cached step loop compiled for it serves every scenario.
Derived quantities (gripper offset, cluster distance) are computed here, once,
from their sources; they are never stored as independent defaults.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from swarm.controller import OPTIONAL_SENSES, sense_mask
from swarm.scenario import Scenario

MODE_TSANKOVA = 0.0
MODE_BECKERS = 1.0


class WorldParams(NamedTuple):
    width: float            # m, arena x extent [seed]
    height: float           # m, arena y extent [seed]
    robot_radius: float     # m, R [seed]
    v_max: float            # m/s [default]
    omega_max: float        # rad/s [default]
    dt: float               # s, integration step [default]
    k_x: float              # 1/s, Kanayama [lit]
    k_y: float              # 1/m^2, Kanayama [lit]
    k_theta: float          # 1/m, Kanayama [lit]
    max_lead: float         # m, reference lead before it is re-anchored at the robot [default]
    ir_reach: float         # m from the robot centre: R + IR range [seed]
    sector_half: float      # rad, half-width of a sensor sector [default]
    r_puck: float           # m [seed]
    gripper_offset: float   # m, centre to gripper point: R + r_puck [default]
    scoop_half: float       # m, half the U's opening less r_puck: |y| the mouth takes
    ahead_reach: float      # m beyond the gripper point [default]
    ahead_tan: float        # tan of the puck-ahead half-angle, seen from the centre [default]
    cluster_dist: float     # m, max centre distance within a cluster: 2 r + gap [seed]
    stack_dist: float       # m, centre distance below which a dropped puck stacks: 2 r
    gripper_mode: float     # MODE_TSANKOVA or MODE_BECKERS
    capacity: float         # pucks the gripper holds: 1, or Beckers threshold - 1
    has_goal: float         # 1 if a goal point exists
    goal_x: float           # m
    goal_y: float           # m
    goal_radius: float      # m
    record_steps: float     # steps between records
    conc_grid_min_pucks: float  # pucks from which the grid concentration method is used
    sense_mask: float       # bit mask of the optional senses the controller reads (SENSE_BITS)
    conc_range: float       # m counted by the concentration detectors; inf: whole arena [seed]
    conc_local: float       # 1 if that range's square covers at most a quarter of the arena
    control_steps: float    # integration steps per control period (sense, decide, track)
    control_dt: float       # s, the control period: control_steps * dt


def gripper_offset(robot_radius: float, r_puck: float) -> float:
    """Distance from a robot's centre to its gripper point, R + r_puck (docs/models.md)."""
    return robot_radius + r_puck


def scoop_width(s: Scenario) -> float:
    """The U's opening (m): ``gripper.scoop_width``, or from ``gripper.scoop_tolerance``
    (a centre within tolerance * r of the axis: 2 r (1 + tolerance)), or the mode's
    default: 3 r (Tsankova, a centre within 0.5 r) or the robot's diameter (Beckers)."""
    g, r = s.gripper, s.pucks.radius
    if g.scoop_width is not None:
        return float(g.scoop_width)
    if g.scoop_tolerance is not None:
        return 2.0 * r * (1.0 + g.scoop_tolerance)
    return 2.0 * s.robots.radius if g.mode == "beckers" else 3.0 * r


def cluster_distance(r_puck: float, gap_diameters: float) -> float:
    """Max centre distance of two pucks in one cluster: 2 r + gap (0.06 m in the canonical task)."""
    return 2.0 * r_puck + gap_diameters * 2.0 * r_puck


def steps_per(seconds: float, dt: float) -> int:
    """Whole steps in ``seconds`` (at least 1), robust to float rounding."""
    return max(1, int(round(seconds / dt)))


def control_steps(s: Scenario) -> int:
    """Integration steps per control period (``time.control_period_s`` / ``time.dt``, 1
    when no period is given)."""
    t = s.time
    return 1 if t.control_period_s is None else int(round(t.control_period_s / t.dt))


def world_params(s: Scenario, senses: frozenset = OPTIONAL_SENSES) -> WorldParams:
    """Flatten a validated scenario into kernel parameters; ``senses`` are the optional
    senses the controller reads (``swarm.controller.OPTIONAL_SENSES``)."""
    R, r = s.robots.radius, s.pucks.radius
    rc = s.sensors.concentration_range
    beckers = s.gripper.mode == "beckers"
    g = s.goal
    k = control_steps(s)
    return WorldParams(
        width=float(s.arena.width),
        height=float(s.arena.height),
        robot_radius=float(R),
        v_max=float(s.robots.v_max),
        omega_max=float(s.robots.omega_max),
        dt=float(s.time.dt),
        k_x=float(s.tracking.k_x),
        k_y=float(s.tracking.k_y),
        k_theta=float(s.tracking.k_theta),
        max_lead=float(s.tracking.max_lead_steps * s.robots.v_max * k * s.time.dt),
        ir_reach=float(R + s.sensors.ir_range),
        sector_half=math.radians(s.sensors.sector_width_deg) / 2.0,
        r_puck=float(r),
        gripper_offset=gripper_offset(R, r),
        scoop_half=0.5 * scoop_width(s) - float(r),
        ahead_reach=float(s.gripper.ahead_reach * 2.0 * r),
        ahead_tan=math.tan(math.radians(s.gripper.ahead_angle_deg)),
        cluster_dist=cluster_distance(r, s.clusters.gap_diameters),
        stack_dist=2.0 * r,
        gripper_mode=MODE_BECKERS if beckers else MODE_TSANKOVA,
        capacity=float(s.gripper.beckers_threshold - 1 if beckers else 1),
        has_goal=0.0 if g is None else 1.0,
        goal_x=0.0 if g is None else float(g.x),
        goal_y=0.0 if g is None else float(g.y),
        goal_radius=0.0 if g is None else float(g.radius),
        record_steps=float(steps_per(s.time.record_every_s, s.time.dt)),
        conc_grid_min_pucks=float(s.engine.conc_grid_min_pucks),
        sense_mask=sense_mask(senses),
        conc_range=math.inf if rc is None else float(rc),
        conc_local=1.0 if rc is not None and (2.0 * rc) ** 2 <= 0.25 * s.arena.width
        * s.arena.height else 0.0,
        control_steps=float(k),
        control_dt=float(k * s.time.dt),
    )
