"""Run one quadruped episode: a fresh world, a driver, fixed control and physics steps.

Loop (one control step, ``spec.control_dt`` = 32 ms)::

    sense   angles(t) = joint angles                         body.read_angles
    decide  targets = driver.act(step, angles)               a Driver (network, pose, ...)
    servo   every servo_dt (4 ms):                           body.drive_servos
                rate_j = clip(gain (target_j - angle_j), +-max_speed)
                then servo_dt / physics_dt physics steps of physics_dt (2 ms)
    check   fall = |torso pitch| > fall_tilt or
                   torso height < fall_height_fraction * standing height (ground mode)
    record  angles, targets, torso pose, foot heights

A driver is any object with ``act(step, angles) -> targets`` (rad, 12 values,
read by the episode before its next call). Targets outside the joint limits
are clipped to them. Randomness (sensor noise) is the driver's business and
comes only from ``swarm.kernels.rng``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np

from legged.quadruped import body
from legged.quadruped.spec import (
    N_JOINTS,
    N_LEGS,
    Mode,
    QuadrupedSpec,
    joint_limits,
    servo_substeps,
    substeps,
)


class Driver(Protocol):
    """Chooses the 12 joint targets (rad) from the measured angles every control step."""

    def act(self, step: int, angles: np.ndarray) -> np.ndarray: ...


class Episode(NamedTuple):
    """What one episode recorded; row k is the state after control step k."""

    dt: float                 # s, control step
    angles: np.ndarray        # (n, 12) rad, measured after the step
    targets: np.ndarray       # (n, 12) rad, commanded during the step
    torso: np.ndarray         # (n, 3) x m, y m, pitch rad (wrapped to (-pi, pi])
    foot_heights: np.ndarray  # (n, 4) m, bottom of each foot disc above the floor
    start_x: float            # m, torso x before the first step
    fell: bool
    fall_step: int            # first control step at which the fall was detected, -1 if none

    @property
    def n_steps(self) -> int:
        return int(self.angles.shape[0])

    @property
    def distance(self) -> float:
        """Forward (+x) torso displacement in m over the recorded steps."""
        if self.n_steps == 0:
            return 0.0
        return float(self.torso[-1, 0] - self.start_x)


def wrap_angle(a: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


def has_fallen(spec: QuadrupedSpec, torso_y: float, torso_pitch: float,
               standing_height: float) -> bool:
    """The fall rule: body tilted past ``fall_tilt`` or torso centre too low."""
    return (abs(wrap_angle(torso_pitch)) > spec.fall_tilt
            or torso_y < spec.fall_height_fraction * standing_height)


def n_control_steps(spec: QuadrupedSpec, duration: float) -> int:
    """Control steps in ``duration`` seconds (rounded to the nearest whole step)."""
    if duration <= 0.0:
        raise ValueError(f"duration must be > 0 s, got {duration}")
    return max(1, int(round(duration / spec.control_dt)))


def simulate(spec: QuadrupedSpec, driver: Driver, duration: float, mode: Mode = "ground",
             stop_on_fall: bool = True, torso_spin: float = 0.0,
             offsets: Sequence[float] | None = None) -> Episode:
    """One episode of ``duration`` s in a freshly built world (never reused).

    torso_spin: initial pitch rate of the torso in rad/s (a push, for tests).
    offsets: start angle of each joint relative to the stance pose (rad).
    """
    robot = body.build(spec, mode, offsets)
    if torso_spin and mode == "ground":
        robot.torso.angular_velocity = float(torso_spin)
    n = n_control_steps(spec, duration)
    n_servo = servo_substeps(spec)
    n_sub = substeps(spec) // n_servo
    dt_phys = spec.physics_dt
    gain, vmax = spec.servo_gain, spec.servo_max_speed
    lo = [joint_limits(spec, j)[0] for j in range(N_JOINTS)]
    hi = [joint_limits(spec, j)[1] for j in range(N_JOINTS)]
    angles_rec = np.zeros((n, N_JOINTS))
    targets_rec = np.zeros((n, N_JOINTS))
    torso_rec = np.zeros((n, 3))
    feet_rec = np.zeros((n, N_LEGS))
    ang = [0.0] * N_JOINTS
    tgt = [0.0] * N_JOINTS
    start_x = float(robot.torso.position.x)
    torso = robot.torso
    fell, fall_step, last = False, -1, n
    body.read_angles(robot, ang)
    sensed = np.array(ang)
    for step in range(n):
        wanted = driver.act(step, sensed)
        for j in range(N_JOINTS):
            w = float(wanted[j])
            tgt[j] = lo[j] if w < lo[j] else (hi[j] if w > hi[j] else w)
        for _ in range(n_sub):
            body.read_angles(robot, ang)
            body.drive_servos(robot, tgt, ang, gain, vmax)
            body.step_physics(robot, dt_phys, n_servo)
        body.read_angles(robot, ang)
        sensed = np.array(ang)
        angles_rec[step] = sensed
        targets_rec[step] = tgt
        x, y = torso.position
        pitch = wrap_angle(torso.angle)
        torso_rec[step] = (x, y, pitch)
        feet_rec[step] = body.foot_heights(robot)
        if mode == "ground" and not fell and has_fallen(spec, y, pitch,
                                                        robot.standing_height):
            fell, fall_step = True, step
            if stop_on_fall:
                last = step + 1
                break
    return Episode(spec.control_dt, angles_rec[:last], targets_rec[:last], torso_rec[:last],
                   feet_rec[:last], start_x, fell, fall_step)


class ConstantPose:
    """A driver holding fixed targets (rad), e.g. the stance pose."""

    def __init__(self, targets: np.ndarray) -> None:
        self.targets = np.asarray(targets, dtype=np.float64)

    def act(self, step: int, angles: np.ndarray) -> np.ndarray:
        return self.targets


class SineGait:
    """A scripted driver: every joint follows stance + a sin(2 pi (f t - lag_leg)).

    amplitude: fraction of each joint's half-range on the side it moves to;
    lags: per leg, in cycles. Used by tests and benchmarks as a known signal.
    """

    def __init__(self, spec: QuadrupedSpec, frequency: float, amplitude: float,
                 lags: tuple[float, float, float, float],
                 type_offsets: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        from legged.quadruped.spec import N_JOINT_TYPES, stance_angle
        self.dt = spec.control_dt
        self.f = float(frequency)
        self.stance = np.array([stance_angle(spec, j) for j in range(N_JOINTS)])
        half = np.array([0.5 * (joint_limits(spec, j)[1] - joint_limits(spec, j)[0])
                         for j in range(N_JOINTS)])
        self.amp = amplitude * half
        self.lag = np.array([lags[j // N_JOINT_TYPES] + type_offsets[j % N_JOINT_TYPES]
                             for j in range(N_JOINTS)])

    def act(self, step: int, angles: np.ndarray) -> np.ndarray:
        t = step * self.dt
        return self.stance + self.amp * np.sin(2.0 * np.pi * (self.f * t - self.lag))
