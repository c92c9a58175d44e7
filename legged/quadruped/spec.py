"""What the planar quadruped is: dimensions, masses, joints, servos, world (docs/quadruped.md).

A ``QuadrupedSpec`` is plain, validated data; ``legged.quadruped.body`` builds a
fresh pymunk ``Space`` from it for every episode. Every number is a [default]
scaled from the Sony Aibo ERS-7 unless marked otherwise; docs/quadruped.md
lists them with their sources.

Frames and signs. The model lives in the sagittal (x, y) plane, x forward (the
head), y up, SI units. A joint angle is the relative angle of the distal
segment with respect to the proximal one (torso for J1), 0 when the segment
points straight down from the torso, positive counter-clockwise, i.e. the
distal end swings forward. Legs are indexed 0 LF, 1 RF, 2 LH, 3 RH
(left/right front/hind); joints are ``leg * 3 + type`` with type 0 J1 hip,
1 J2 knee, 2 J3 ankle. Left and right legs share the plane (their hips
coincide) and never collide with each other (one shape-filter group).
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

N_LEGS = 4
N_JOINT_TYPES = 3
N_JOINTS = N_LEGS * N_JOINT_TYPES          # 12 [seed]
LEG_NAMES = ("LF", "RF", "LH", "RH")
JOINT_TYPE_NAMES = ("J1", "J2", "J3")       # hip, knee, ankle
FRONT_LEGS = (0, 1)
HIND_LEGS = (2, 3)


def joint_index(leg: int, joint_type: int) -> int:
    """Flat index of joint ``joint_type`` (0 J1, 1 J2, 2 J3) of ``leg`` (0..3)."""
    return leg * N_JOINT_TYPES + joint_type


def joint_name(j: int) -> str:
    """``"LF.J1"`` style name of flat joint index ``j``."""
    return f"{LEG_NAMES[j // N_JOINT_TYPES]}.{JOINT_TYPE_NAMES[j % N_JOINT_TYPES]}"


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class QuadrupedSpec(_Frozen):
    """The robot and its world; one instance is one (possibly perturbed) world.

    Lengths in m, masses in kg, angles in rad, torques in N m, times in s.
    Joint-limit and stance tuples are (J1, J2, J3) for the front legs; the hind
    legs mirror J2 and J3 (knee bends the other way, like a dog's stifle) and
    J1 keeps its range.
    """

    # ---- body, scaled from the Aibo ERS-7 (1.65 kg, ~0.13 m hip spacing) [default]
    torso_length: float = Field(0.20, gt=0.05, le=1.0)      # m, box length (head lumped in)
    torso_height: float = Field(0.06, gt=0.01, le=0.5)      # m, box height
    torso_mass: float = Field(1.00, gt=0.0, le=20.0)        # kg, body + head + battery
    hip_spacing: float = Field(0.13, gt=0.02, le=1.0)       # m, front-to-hind hip distance
    thigh_length: float = Field(0.0695, gt=0.005, le=0.5)   # m, ERS-7 upper leg
    shank_length: float = Field(0.0490, gt=0.005, le=0.5)   # m, ERS-7 lower leg minus foot
    foot_length: float = Field(0.0250, gt=0.005, le=0.5)    # m, the added ankle segment
    thigh_mass: float = Field(0.09, gt=0.0, le=5.0)         # kg
    shank_mass: float = Field(0.06, gt=0.0, le=5.0)         # kg
    foot_mass: float = Field(0.02, gt=0.0, le=5.0)          # kg
    leg_radius: float = Field(0.008, gt=0.0, le=0.05)       # m, capsule radius of a segment
    foot_radius: float = Field(0.010, gt=0.0, le=0.05)      # m, contact disc at the foot tip

    # ---- joints [default, ERS-7-like ranges narrowed to the sagittal plane]
    limits_low: tuple[float, float, float] = (-1.0, -0.2, -1.0)    # rad, front J1, J2, J3
    limits_high: tuple[float, float, float] = (1.0, 1.8, 1.0)      # rad
    stance: tuple[float, float, float] = (-0.35, 0.70, -0.35)      # rad, front standing pose

    # ---- servos: torque-limited P position loop on a velocity motor [default]
    servo_gain: float = Field(20.0, gt=0.0, le=1000.0)      # 1/s, rate = gain * angle error
    servo_max_speed: float = Field(5.2, gt=0.0, le=100.0)   # rad/s, ERS-7 ~300 deg/s
    servo_max_torque: float = Field(0.6, gt=0.0, le=100.0)  # N m

    # ---- world
    gravity: float = Field(9.81, ge=0.0, le=100.0)          # m/s^2
    ground_friction: float = Field(0.8, ge=0.0, le=5.0)     # friction coefficient of the floor
    foot_friction: float = Field(1.0, ge=0.0, le=5.0)       # pymunk multiplies the two
    physics_dt: float = Field(0.002, gt=0.0, le=0.032)      # s, fixed physics step
    servo_dt: float = Field(0.004, gt=0.0, le=0.032)        # s, servo P-loop update period
    control_dt: float = Field(0.032, gt=0.0, le=1.0)        # s, control step [default]
    solver_iterations: int = Field(10, ge=1, le=100)        # pymunk Space.iterations
    air_height: float = Field(0.40, gt=0.0, le=10.0)        # m, torso centre when held
    air_upside_down: bool = True                            # "lying on its back" [seed]

    # ---- fall detection [default]
    fall_tilt: float = Field(0.70, gt=0.0, le=3.2)          # rad, |torso pitch| above = fall
    fall_height_fraction: float = Field(0.55, gt=0.0, lt=1.0)  # of standing torso height

    # ---- sensors and actuators: Gaussian noise on the normalised signals
    sensor_noise: float = Field(0.0, ge=0.0, le=1.0)        # sd of normalised reading (range 2)
    actuator_noise: float = Field(0.0, ge=0.0, le=1.0)      # sd of normalised command (range 2)

    @model_validator(mode="after")
    def _check_geometry(self) -> QuadrupedSpec:
        for name, lo, hi in zip(JOINT_TYPE_NAMES, self.limits_low, self.limits_high,
                                strict=True):
            if not lo < hi:
                raise ValueError(f"limits_low[{name}] must be < limits_high[{name}], "
                                 f"got {lo} >= {hi}")
        for name, lo, s, hi in zip(JOINT_TYPE_NAMES, self.limits_low, self.stance,
                                   self.limits_high, strict=True):
            if not lo <= s <= hi:
                raise ValueError(f"stance[{name}] must lie in [{lo}, {hi}], got {s}")
        if self.hip_spacing > self.torso_length:
            raise ValueError(f"hip_spacing must be <= torso_length ({self.torso_length}), "
                             f"got {self.hip_spacing}")
        for big, small in (("control_dt", "servo_dt"), ("servo_dt", "physics_dt")):
            n_sub = getattr(self, big) / getattr(self, small)
            if abs(n_sub - round(n_sub)) > 1e-9 or round(n_sub) < 1:
                raise ValueError(f"{big} ({getattr(self, big)}) must be a whole multiple of "
                                 f"{small} ({getattr(self, small)})")
        return self


Mode = Literal["ground", "air"]


def substeps(spec: QuadrupedSpec) -> int:
    """Physics steps per control step."""
    return int(round(spec.control_dt / spec.physics_dt))


def servo_substeps(spec: QuadrupedSpec) -> int:
    """Physics steps per servo update."""
    return int(round(spec.servo_dt / spec.physics_dt))


def leg_sign(leg: int) -> float:
    """+1 for front legs, -1 for hind legs: hind J2/J3 ranges and stance are mirrored."""
    return 1.0 if leg in FRONT_LEGS else -1.0


def joint_limits(spec: QuadrupedSpec, j: int) -> tuple[float, float]:
    """(low, high) limit in rad of flat joint ``j``."""
    leg, t = divmod(j, N_JOINT_TYPES)
    lo, hi = spec.limits_low[t], spec.limits_high[t]
    if t == 0 or leg_sign(leg) > 0:
        return lo, hi
    return -hi, -lo


def stance_angle(spec: QuadrupedSpec, j: int) -> float:
    """Standing-pose angle in rad of flat joint ``j``."""
    leg, t = divmod(j, N_JOINT_TYPES)
    if t == 0:
        return spec.stance[0] * leg_sign(leg)
    return spec.stance[t] * leg_sign(leg)


def total_mass(spec: QuadrupedSpec) -> float:
    """Mass of the whole robot in kg."""
    return spec.torso_mass + N_LEGS * (spec.thigh_mass + spec.shank_mass + spec.foot_mass)
