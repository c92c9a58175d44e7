"""Khepera, arena and episode parameters (docs/legged.md §3), one documented field each."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

IR_ANGLES_DEG = (90.0, 45.0, 10.0, -10.0, -45.0, -90.0)   # deg from heading, left +, [seed]

# module order of the 11 IHUs (index = position in the network and in x/y)
IR_MODULES = tuple(f"ir{i}" for i in range(6))
MODULES = IR_MODULES + ("barrier", "wheel_l", "wheel_r", "arm", "gripper")
I_BARRIER, I_WHEEL_L, I_WHEEL_R, I_ARM, I_GRIPPER = 6, 7, 8, 9, 10

# object states
ON_FLOOR, HELD, OUTSIDE = 0, 1, 2

# gripper events
EV_NONE, EV_GRASP, EV_DROP, EV_OUTSIDE = 0, 1, 2, 3


class KheperaParams(NamedTuple):
    """Robot, sensors, arena and episode length (SI units)."""

    radius: float = 0.0275          # m, Khepera I body [seed]
    wheel_base: float = 0.053       # m [seed]
    v_max: float = 0.08             # m/s per wheel [default; Nolfi 1997 used ~8 cm/s]
    dt: float = 0.1                 # s per control step [default; lit: Nolfi 100 ms cycles]
    arena_w: float = 0.60           # m [default; lit: Nolfi 1997 arena 60 x 35 cm]
    arena_h: float = 0.35           # m [default, same source]
    n_objects: int = 5              # cylindrical objects [seed]
    r_object: float = 0.0115        # m, object radius [default]
    ir_range: float = 0.05          # m, IR reading reaches 0 at this distance [seed ~5 cm]
    grip_tol: float = 1.0           # object centre within grip_tol * r_object of the
    #                                 gripper point breaks the barrier [default]
    release_margin: float = 0.01    # m: arm up, gripper point within r_object + this of a
    #                                 wall -> a released object is put outside [default]
    touch_eps: float = 1e-4         # m: body this close to a wall counts as touching [default]
    arm_time: float = 0.5           # s: the arm takes this long to go up or down [default]
    grip_time: float = 0.5          # s: the gripper takes this long to close or open [default]
    cover_cell: float = 0.06        # m: side of the coverage grid cells (10 x 6 in the
    #                                 default arena) [default]
    place_margin: float = 0.05      # m: objects start at least this far from walls [default]
    place_gap: float = 0.03         # m: free gap between start objects / robot [default]
    steps: int = 300                # control steps per episode (30 s) [default, measured
    #                                 to make the 30-run study fit on 2 cores]


def coverage_grid(p: KheperaParams) -> tuple[int, int]:
    """Cells (n_x, n_y) of the coverage grid over the arena."""
    return (max(1, int(np.ceil(p.arena_w / p.cover_cell - 1e-9))),
            max(1, int(np.ceil(p.arena_h / p.cover_cell - 1e-9))))


def gripper_offset(p: KheperaParams) -> float:
    """Distance from the body centre to the gripper point (object centre when gripped)."""
    return p.radius + p.r_object


def ir_angles() -> np.ndarray:
    """IR sensor directions, rad from the heading, (6,)."""
    return np.deg2rad(np.array(IR_ANGLES_DEG))


def check_params(p: KheperaParams) -> KheperaParams:
    """Return ``p`` or raise ``ValueError`` naming the bad field and its valid range."""
    positive = ("radius", "wheel_base", "v_max", "dt", "arena_w", "arena_h", "r_object",
                "ir_range", "grip_tol", "touch_eps", "arm_time", "grip_time", "cover_cell")
    for name in positive:
        if not getattr(p, name) > 0:
            raise ValueError(f"KheperaParams.{name} must be > 0, got {getattr(p, name)}")
    for name in ("release_margin", "place_margin", "place_gap"):
        if not getattr(p, name) >= 0:
            raise ValueError(f"KheperaParams.{name} must be >= 0, got {getattr(p, name)}")
    if not 0 <= int(p.n_objects) <= 20:
        raise ValueError(f"KheperaParams.n_objects must be in [0, 20], got {p.n_objects}")
    if int(p.steps) < 1:
        raise ValueError(f"KheperaParams.steps must be >= 1, got {p.steps}")
    if min(p.arena_w, p.arena_h) < 2 * (p.place_margin + p.radius):
        raise ValueError("KheperaParams.arena_w/arena_h too small for the robot and margins")
    return p
