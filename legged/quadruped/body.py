"""Build a fresh pymunk world for one quadruped episode, and drive its servos.

``build(spec, mode)`` returns a ``Robot``: the ``Space`` plus the handles an
episode needs (13 bodies, 12 motors) as plain lists in joint order. A world is
never copied or rewound: Chipmunk keeps cached contact impulses inside a space
(pymunk#181), so the only way to get "the same start" twice is to build again
from the spec, which is what every evaluation does.

Servo model (torque-limited position servo). Each joint carries a pymunk
``SimpleMotor`` whose ``max_force`` is the torque limit; before every physics
step its rate is set to ``clip(gain * (target - angle), +-max_speed)``. This is
a proportional position loop on an implicit, torque-saturated velocity
constraint: stiff and stable at a 4 ms physics step, unlike an explicit PD
torque, which needs a much smaller step at these inertias. A
``RotaryLimitJoint`` enforces the joint limits; a ``PivotJoint`` makes the
hinge. All robot shapes share one non-zero shape-filter group, so no two robot
parts collide (in particular the left and right legs, which share the plane);
they collide with the ground only.

Modes: ``"ground"`` starts the robot standing in its stance pose with the
lowest foot touching the floor; ``"air"`` pins the torso (a kinematic body) at
``spec.air_height``, upside down if ``spec.air_upside_down`` — the chapter's
robot "lying on its back" — so the legs swing freely.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import pymunk
from pymunk._chipmunk import lib as _cp

from legged.quadruped.spec import (
    FRONT_LEGS,
    N_JOINT_TYPES,
    N_JOINTS,
    N_LEGS,
    Mode,
    QuadrupedSpec,
    joint_limits,
    stance_angle,
)

ROBOT_GROUP = 1       # shape-filter group: robot parts never collide with each other
GROUND_Y = 0.0        # m, height of the floor surface


@dataclass
class Robot:
    """Handles into one freshly built world; lists are in joint/leg order."""

    space: pymunk.Space
    torso: pymunk.Body
    segments: list[pymunk.Body]       # 12, joint j drives segments[j] (thigh, shank, foot)
    parents: list[pymunk.Body]        # 12, the proximal body of joint j
    motors: list[pymunk.SimpleMotor]  # 12
    feet: list[pymunk.Body]           # 4 foot bodies
    foot_tip: tuple[float, float]     # local coordinates of the contact disc centre
    foot_radius: float                # m
    mode: str
    standing_height: float            # m, torso centre height in the stance pose
    # Chipmunk handles for the per-step loop (see ``read_angles``): the torso's
    # and the 12 segments' cpBody pointers, joint j's parent's index among them,
    # and the 12 cpSimpleMotor pointers.
    body_ptrs: list = field(default_factory=list, repr=False)
    parent_index: list[int] = field(default_factory=list, repr=False)
    motor_ptrs: list = field(default_factory=list, repr=False)
    stepped: bool = False             # True once pymunk's own Space.step has run


def hip_anchor(spec: QuadrupedSpec, leg: int) -> tuple[float, float]:
    """Hip position in the torso frame: bottom face, front or hind end."""
    x = 0.5 * spec.hip_spacing if leg in FRONT_LEGS else -0.5 * spec.hip_spacing
    return (x, -0.5 * spec.torso_height)


def segment_lengths(spec: QuadrupedSpec) -> tuple[float, float, float]:
    """(thigh, shank, foot) lengths in m."""
    return (spec.thigh_length, spec.shank_length, spec.foot_length)


def start_angles(spec: QuadrupedSpec, offsets: Sequence[float] | None = None) -> list[float]:
    """The 12 start angles (rad): stance + ``offsets``, clipped to the joint limits."""
    out = []
    for j in range(N_JOINTS):
        a = stance_angle(spec, j) + (float(offsets[j]) if offsets is not None else 0.0)
        lo, hi = joint_limits(spec, j)
        out.append(min(hi, max(lo, a)))
    return out


def stance_foot_drop(spec: QuadrupedSpec, leg: int,
                     angles: Sequence[float] | None = None) -> float:
    """Vertical distance (m) from hip to the bottom of the foot disc, torso level.

    angles: the 12 joint angles (default: the stance pose).
    """
    drop, absolute = 0.0, 0.0
    for t, length in enumerate(segment_lengths(spec)):
        j = leg * N_JOINT_TYPES + t
        absolute += stance_angle(spec, j) if angles is None else angles[j]
        drop += length * math.cos(absolute)
    return drop + spec.foot_radius


def standing_height(spec: QuadrupedSpec, angles: Sequence[float] | None = None) -> float:
    """Torso-centre height (m) on flat ground with the lowest foot touching.

    angles: the 12 joint angles (default: the stance pose, the reference of the
    fall rule).
    """
    return 0.5 * spec.torso_height + max(stance_foot_drop(spec, leg, angles)
                                         for leg in range(N_LEGS))


def _segment_moment(mass: float, length: float, radius: float) -> float:
    return pymunk.moment_for_segment(mass, (0.0, 0.5 * length), (0.0, -0.5 * length), radius)


def build(spec: QuadrupedSpec, mode: Mode = "ground",
          offsets: Sequence[float] | None = None) -> Robot:
    """A new ``Space`` holding the robot (and the floor in ground mode).

    The robot starts in its stance pose, or with joint j at stance +
    ``offsets[j]`` (rad, clipped to the limits): a varied start pose. On the
    ground the torso is level and its height puts the lowest foot on the floor.
    """
    if mode not in ("ground", "air"):
        raise ValueError(f"mode must be 'ground' or 'air', got {mode!r}")
    if offsets is not None and len(offsets) != N_JOINTS:
        raise ValueError(f"offsets must hold {N_JOINTS} angles, got {len(offsets)}")
    pose = start_angles(spec, offsets)
    space = pymunk.Space()
    space.gravity = (0.0, -spec.gravity)
    space.iterations = spec.solver_iterations
    robot_filter = pymunk.ShapeFilter(group=ROBOT_GROUP)

    h_stand = standing_height(spec)
    if mode == "ground":
        torso = pymunk.Body(spec.torso_mass,
                            pymunk.moment_for_box(spec.torso_mass,
                                                  (spec.torso_length, spec.torso_height)))
        torso.position = (0.0, GROUND_Y + (h_stand if offsets is None
                                            else standing_height(spec, pose)))
        torso.angle = 0.0
    else:
        torso = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        torso.position = (0.0, spec.air_height)
        torso.angle = math.pi if spec.air_upside_down else 0.0
    box = pymunk.Poly.create_box(torso, (spec.torso_length, spec.torso_height))
    box.filter = robot_filter
    box.friction = spec.foot_friction
    space.add(torso, box)

    lengths = segment_lengths(spec)
    masses = (spec.thigh_mass, spec.shank_mass, spec.foot_mass)
    segments: list[pymunk.Body] = []
    parents: list[pymunk.Body] = []
    motors: list[pymunk.SimpleMotor] = []
    feet: list[pymunk.Body] = []
    for leg in range(N_LEGS):
        parent = torso
        joint_world = torso.local_to_world(hip_anchor(spec, leg))
        anchor_parent = hip_anchor(spec, leg)
        absolute = torso.angle
        for t in range(N_JOINT_TYPES):
            j = leg * N_JOINT_TYPES + t
            length = lengths[t]
            absolute += pose[j]
            body = pymunk.Body(masses[t], _segment_moment(masses[t], length, spec.leg_radius))
            # segment points along the body's local -y; 0 rad = straight down from the torso
            down = (math.sin(absolute), -math.cos(absolute))
            body.position = (joint_world[0] + 0.5 * length * down[0],
                             joint_world[1] + 0.5 * length * down[1])
            body.angle = absolute
            shape = pymunk.Segment(body, (0.0, 0.5 * length), (0.0, -0.5 * length),
                                   spec.leg_radius)
            shape.filter = robot_filter
            shape.friction = spec.foot_friction
            space.add(body, shape)
            lo, hi = joint_limits(spec, j)
            pivot = pymunk.PivotJoint(parent, body, anchor_parent, (0.0, 0.5 * length))
            limit = pymunk.RotaryLimitJoint(parent, body, lo, hi)
            motor = pymunk.SimpleMotor(parent, body, 0.0)
            motor.max_force = spec.servo_max_torque
            space.add(pivot, limit, motor)
            segments.append(body)
            parents.append(parent)
            motors.append(motor)
            parent = body
            anchor_parent = (0.0, -0.5 * length)
            joint_world = (joint_world[0] + length * down[0], joint_world[1] + length * down[1])
        tip = pymunk.Circle(parent, spec.foot_radius, (0.0, -0.5 * lengths[2]))
        tip.filter = robot_filter
        tip.friction = spec.foot_friction
        space.add(tip)
        feet.append(parent)

    if mode == "ground":
        ground = pymunk.Segment(space.static_body, (-100.0, GROUND_Y - 0.01),
                                (100.0, GROUND_Y - 0.01), 0.01)
        ground.friction = spec.ground_friction
        space.add(ground)
    bodies = [torso, *segments]
    return Robot(space, torso, segments, parents, motors, feet,
                 (0.0, -0.5 * lengths[2]), spec.foot_radius, mode, h_stand,
                 body_ptrs=[b._body for b in bodies],
                 parent_index=[next(i for i, b in enumerate(bodies) if b is p)
                               for p in parents],
                 motor_ptrs=[m._constraint for m in motors])


# The per-step loop reads 13 body angles and sets 12 motor rates 250-500 times per
# simulated second; through pymunk's Python properties that was ~40 % of an episode's
# wall time. ``read_angles`` and ``drive_servos`` make the same Chipmunk calls
# directly on the handles kept in ``Robot`` (pymunk's ``Body._body`` and
# ``Constraint._constraint``); ``read_angles_public`` is the property-based reference
# the tests compare them with.

def read_angles(robot: Robot, out: list[float]) -> None:
    """Write the 12 joint angles (rad, child minus parent body angle) into ``out``."""
    get = _cp.cpBodyGetAngle
    ang = [get(b) for b in robot.body_ptrs]
    par = robot.parent_index
    for j in range(N_JOINTS):
        out[j] = ang[j + 1] - ang[par[j]]


def step_physics(robot: Robot, dt: float, n: int) -> None:
    """Advance the world ``n`` fixed steps of ``dt`` s.

    A robot's world has no callbacks and adds or removes nothing while it runs,
    so after pymunk's first ``Space.step`` (which checks the bodies once) the
    rest of ``Space.step`` is bookkeeping around ``cpSpaceStep``, called here
    directly.
    """
    space = robot.space
    if not robot.stepped:
        space.step(dt)
        robot.stepped = True
        n -= 1
    step, ptr = _cp.cpSpaceStep, space._space
    for _ in range(n):
        step(ptr, dt)


def read_angles_public(robot: Robot, out: list[float]) -> None:
    """``read_angles`` through pymunk's public ``Body.angle`` (the reference)."""
    segs, pars = robot.segments, robot.parents
    for j in range(N_JOINTS):
        out[j] = segs[j].angle - pars[j].angle


def drive_servos(robot: Robot, targets: list[float], angles: list[float], gain: float,
                 max_speed: float) -> None:
    """Set every motor's rate for one physics step (P loop, speed-clipped).

    Chipmunk's SimpleMotor drives ``b.w - a.w`` to ``-rate``, hence the sign.
    """
    set_rate = _cp.cpSimpleMotorSetRate
    motors = robot.motor_ptrs
    for j in range(N_JOINTS):
        w = gain * (targets[j] - angles[j])
        if w > max_speed:
            w = max_speed
        elif w < -max_speed:
            w = -max_speed
        set_rate(motors[j], -w)


def foot_heights(robot: Robot) -> list[float]:
    """Height (m) of the bottom of each foot disc above the floor."""
    tip, r = robot.foot_tip, robot.foot_radius
    return [foot.local_to_world(tip)[1] - r - GROUND_Y for foot in robot.feet]
