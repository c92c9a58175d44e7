"""The 24-IHU controller of the quadruped: one position-sensor IHU and one motor IHU per joint.

Module order (``network.modules``): for joint j = leg * 3 + type (see
``spec``), module ``2 j`` is the sensor IHU ``"<leg>_<J>_pos"`` and module
``2 j + 1`` the motor IHU ``"<leg>_<J>_mot"``.

Connections (``dst`` reads ``y_src(t-1)``), in genome order:

* pair links: ``pos -> mot`` and ``mot -> pos`` of every joint (24);
* group links: every IHU of a joint-type group (8 IHUs: 4 joints x 2) from
  the 6 IHUs of its group outside its own pair (24 x 6 = 144);
* coupling links: every IHU from the 16 IHUs of the two other groups
  (24 x 16 = 384), the chapter's "16 new inputs per IHU" [seed].

Signals. A sensor IHU's own input is its joint angle mapped to [-1, 1]
piecewise linearly (low limit -> -1, stance angle -> 0, high limit -> +1),
plus Gaussian noise of sd ``spec.sensor_noise`` drawn from
``rng.normal(seed, STREAM_SENSOR_NOISE, joint, step, 0)``. A motor IHU's
output y in (-1, 1), plus Gaussian noise of sd ``spec.actuator_noise`` (from
``rng.normal(seed, STREAM_ACTUATOR_NOISE, joint, step, 0)``), clipped to
[-1, 1], is mapped back the same way to the servo target, so an inactive (or
silent) motor IHU holds its joint in the stance pose when there is no actuator
noise. A motor IHU's own input is its last command as executed, i.e. the
normalised target the servo received at the previous step, noise excluded
(targets never leave the limits, so this equals its previous output and adds
to ``w_ii``; kept for the IHU module definition of docs/legged.md).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from legged.conditions import STREAM_ACTUATOR_NOISE
from legged.ihu import (
    Connection,
    Module,
    Network,
    NetworkArrays,
    build_network,
    connection_name,
    ihu_forward,
)
from legged.quadruped.spec import (
    JOINT_TYPE_NAMES,
    LEG_NAMES,
    N_JOINT_TYPES,
    N_JOINTS,
    QuadrupedSpec,
    joint_limits,
    stance_angle,
)
from swarm.kernels import rng

N_MODULES = 2 * N_JOINTS     # 24 IHUs [seed]


def sensor_name(j: int) -> str:
    return f"{LEG_NAMES[j // N_JOINT_TYPES]}_{JOINT_TYPE_NAMES[j % N_JOINT_TYPES]}_pos"


def motor_name(j: int) -> str:
    return f"{LEG_NAMES[j // N_JOINT_TYPES]}_{JOINT_TYPE_NAMES[j % N_JOINT_TYPES]}_mot"


def module_names() -> list[str]:
    """The 24 module names in network order (sensor, motor per joint)."""
    out = []
    for j in range(N_JOINTS):
        out += [sensor_name(j), motor_name(j)]
    return out


def joint_of_module(i: int) -> int:
    return i // 2


def type_of_module(i: int) -> int:
    return joint_of_module(i) % N_JOINT_TYPES


def pair_links(joints: range | list[int]) -> list[tuple[str, str]]:
    """Sensor <-> motor links of the given joints."""
    out = []
    for j in joints:
        out += [(sensor_name(j), motor_name(j)), (motor_name(j), sensor_name(j))]
    return out


def group_links() -> list[tuple[str, str]]:
    """Within each joint-type group, links from the 6 IHUs outside the destination's pair."""
    names = module_names()
    out = []
    for dst in range(N_MODULES):
        for src in range(N_MODULES):
            if (type_of_module(src) == type_of_module(dst)
                    and joint_of_module(src) != joint_of_module(dst)):
                out.append((names[src], names[dst]))
    return out


def coupling_links() -> list[tuple[str, str]]:
    """Links between the three joint-type groups: 16 inputs per IHU."""
    names = module_names()
    out = []
    for dst in range(N_MODULES):
        for src in range(N_MODULES):
            if type_of_module(src) != type_of_module(dst):
                out.append((names[src], names[dst]))
    return out


def build_quadruped_network() -> Network:
    """The full 24-IHU network (every connection any protocol evolves)."""
    names = module_names()
    modules = [Module(n, "sensor" if i % 2 == 0 else "actuator") for i, n in enumerate(names)]
    links = pair_links(range(N_JOINTS)) + group_links() + coupling_links()
    return build_network(modules, [Connection(s, d) for s, d in links])


def copy_joint_module(network: Network, genome: np.ndarray, src: int,
                      dst: list[int] | range) -> np.ndarray:
    """A copy of ``genome`` in which every joint of ``dst`` has joint ``src``'s module.

    The module of a joint is its sensor IHU, its motor IHU (3 genes each) and
    the two pair links between them; nothing else changes.
    """
    out = np.array(genome, dtype=np.float64)
    sl = network.slices
    for j in dst:
        for name_of in (sensor_name, motor_name):
            out[sl[name_of(j)]] = genome[sl[name_of(src)]]
        for (a, b), (c, d) in zip(pair_links([j]), pair_links([src]), strict=True):
            out[sl[connection_name(a, b)]] = genome[sl[connection_name(c, d)]]
    return out


class JointMap:
    """Per-joint arrays for the angle <-> [-1, 1] mapping (rad)."""

    def __init__(self, spec: QuadrupedSpec) -> None:
        self.low = np.array([joint_limits(spec, j)[0] for j in range(N_JOINTS)])
        self.high = np.array([joint_limits(spec, j)[1] for j in range(N_JOINTS)])
        self.stance = np.array([stance_angle(spec, j) for j in range(N_JOINTS)])


@njit(cache=True)
def normalise(angle, low, stance, high):
    """Angle (rad) -> [-1, 1]: low -> -1, stance -> 0, high -> +1, piecewise linear."""
    if angle >= stance:
        return (angle - stance) / (high - stance)
    return (angle - stance) / (stance - low)


@njit(cache=True)
def denormalise(u, low, stance, high):
    """Inverse of ``normalise`` for u in [-1, 1]."""
    if u >= 0.0:
        return stance + u * (high - stance)
    return stance + u * (stance - low)


@njit(cache=True)
def control_tick(arrs, params, active, angles, low, stance, high, noise_sd, seed, step,
                 stream, x, y_prev, y_out, targets, actuator_sd=0.0, actuator_stream=0):
    """One controller step: sense, IHU forward pass, targets (rad) for the 12 servos.

    angles, low, stance, high, targets (12,); x, y_prev, y_out (24,) work/state
    arrays; y_out receives y(t). Module 2j is joint j's sensor, 2j+1 its motor.
    Noise: N(0, noise_sd^2) on each normalised reading, N(0, actuator_sd^2) on
    each normalised command before it is clipped to [-1, 1] and mapped to the
    servo target (the motor IHU's own input stays its noiseless output).
    """
    for j in range(angles.shape[0]):
        s = normalise(angles[j], low[j], stance[j], high[j])
        if noise_sd > 0.0:
            s += noise_sd * rng.normal(seed, stream, j, step, 0)
        x[2 * j] = s
        x[2 * j + 1] = y_prev[2 * j + 1]      # last command as executed (normalised)
    ihu_forward(arrs, params, x, y_prev, active, y_out)
    for j in range(angles.shape[0]):
        u = y_out[2 * j + 1]
        if actuator_sd > 0.0:
            u += actuator_sd * rng.normal(seed, actuator_stream, j, step, 0)
        if u > 1.0:
            u = 1.0
        elif u < -1.0:
            u = -1.0
        targets[j] = denormalise(u, low[j], stance[j], high[j])


class NetworkDriver:
    """Drives the quadruped with an IHU network (genome + active-module mask)."""

    def __init__(self, network: Network, genome: np.ndarray, active: np.ndarray,
                 spec: QuadrupedSpec, seed: int) -> None:
        genome = np.ascontiguousarray(genome, dtype=np.float64)
        if genome.shape != (network.n_params,):
            raise ValueError(f"genome must have shape ({network.n_params},), "
                             f"got {genome.shape}")
        active = np.ascontiguousarray(active, dtype=np.bool_)
        if active.shape != (network.n_modules,) or network.n_modules != N_MODULES:
            raise ValueError(f"active must have shape ({N_MODULES},), got {active.shape}")
        if seed < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        self.arrs: NetworkArrays = network.arrays
        self.genome = genome
        self.active = active
        self.map = JointMap(spec)
        self.noise = float(spec.sensor_noise)
        self.actuator_noise = float(spec.actuator_noise)
        self.seed = int(seed)
        self.x = np.zeros(N_MODULES)
        self.y_prev = np.zeros(N_MODULES)
        self.y = np.zeros(N_MODULES)
        self.targets = np.zeros(N_JOINTS)

    def act(self, step: int, angles: np.ndarray) -> np.ndarray:
        m = self.map
        control_tick(self.arrs, self.genome, self.active, np.ascontiguousarray(angles),
                     m.low, m.stance, m.high, self.noise, self.seed, step,
                     rng.STREAM_SENSOR_NOISE, self.x, self.y_prev, self.y, self.targets,
                     self.actuator_noise, STREAM_ACTUATOR_NOISE)
        self.y_prev, self.y = self.y, self.y_prev
        return self.targets
