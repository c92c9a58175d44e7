"""immune: an idiotypic immune network chooses the behaviour (docs/models.md §3).

Two networks, both run by the one core in ``controllers._idiotypic``
[seed: Tsankova et al. 2007 used two networks; lit: Ishiguro 1995, Watanabe
1999, Farmer 1986]:

**Navigator** (12 antibodies, 12 epitope entries). Antigen g:

- g[0:5]   obstacle epitope: the 5 IR bits S1..S5;
- g[5:10]  goal epitope: one-hot of the goal sector -- in foraging the sector of
  C_max when holding, of the minimum non-zero C_i when empty [seed: the
  "0 0 0 1 0" / "1 0 0 0 0" example]; in navigation the sector holding the
  goal bearing (docs/models.md §6); all zero when there is no goal;
- g[10]    "clear": no IR bit set;
- g[11]    "boxed": S2, S3 and S4 all set, or the last move was clipped with
  an obstacle ahead.

Antibodies [default] and their paratopes (P_ik = 1 unless stated):
A1-A5 "go toward S_i" (goal bit i), A6-A10 "turn away from an obstacle in
S_i" (IR bit i), A11 "go straight" (clear, weight ``w_clear``), A12 "back off
and turn" (boxed). The matrix m_ij (i is suppressed by j, j stimulated by i):
go S_i by avoid S_i (``s_obstacle``) and by avoid of the neighbouring sectors
(``s_obstacle_adj``); go straight by avoid S2-S4 (``s_obstacle``) and by every
go-toward antibody (``s_goal_straight``: a goal beats wandering). Because one
matrix both suppresses i and stimulates j, every cross weight obeys
beta - k < alpha m_ij < k (see docs/models.md): the suppressor is then not
woken by the antibody it suppresses, yet wins against it. Ties of a_i
(several antibodies at the ceiling) go to back-off, then avoiding, then
goal-following, then straight; back-off has no cross terms and wins by this
rank while the robot is boxed in. With every antibody at the floor, A11 acts.

Actions: go toward S_i tracks the heading theta + centre(S_i) at
``cruise_speed`` (MODE_HEADING; the foraging goal's own heading for the goal's
sector with ``steer_to_pucks``); turn away creeps at ``avoid_speed`` turning
at ``avoid_omega`` away from the sector (S1, S2 -> right; S4, S5 -> left; S3
-> the side with fewer IR bits, else the side drawn when the avoidance
episode began); straight drives at ``cruise_speed``; back off reverses at
``backoff_speed`` turning at ``backoff_omega`` to the episode's side.

Foraging goal: the sector is read from the detectors every ``steer_period_s``
(and after a put-down) and kept as a world heading in between; the goal
epitope each step is the sector of that heading (behind the robot: S1 or S5).
Re-reading the detectors every step makes the robot chase sector boundaries
in circles (see docs/models.md). With ``steer_to_pucks`` = 1 [default,
revised] the goal is the centroid of the chosen sector's pucks
(``OBS_CONC_BEARING``, ``OBS_CONC_DISTANCE``), kept as a world point that the
heading re-aims at every step (until within ``goal_reach_m``), and "go toward
S_i" of the goal's sector tracks that heading itself; with 0 the goal is the
heading of the sector's centre and every "go toward S_i" tracks its sector's
centre, which can circle a pile at a wide bearing for ever (each turn stops
short of it; see docs/models.md).

**Pick-up network** (3 antibodies, 3 epitopes): antigen g = (empty and a puck
ahead, holding and a puck ahead -- the "two pucks" threshold [seed] --, no
puck ahead); antibodies pick up, put down, ignore, each matching its own
epitope and suppressing the other two (``p_suppress``). Put-down triggers the
shared manoeuvre: back off, turn by a random angle (docs/models.md §1 rule 3); no
pick-up during it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from controllers import _idiotypic as net
from controllers import _motion as mo
from swarm.controller import (
    CMD_HEADING,
    CMD_MODE,
    CMD_OMEGA,
    CMD_SPEED,
    CMD_V,
    DECIDE_SIG,
    GRIP_DROP,
    GRIP_KEEP,
    GRIP_PICK,
    MODE_HEADING,
    MODE_VELOCITY,
    OBS_BLOCKED,
    OBS_CONC,
    OBS_CONC_BEARING,
    OBS_CONC_DISTANCE,
    OBS_DT,
    OBS_GOAL_BEARING,
    OBS_GRIP_EVENT,
    OBS_HAS_GOAL,
    OBS_HOLDING,
    OBS_IR,
    OBS_PUCK_AHEAD,
    OBS_THETA,
    OBS_X,
    OBS_Y,
    SENSE_CONCENTRATION,
    Controller,
    field_index,
)
from swarm.kernels import rng
from swarm.kernels.kinematics import wrap_angle

STREAM = rng.STREAM_CONTROLLER + 3


class Params(NamedTuple):
    # motion
    cruise_speed: float = 0.1          # m/s, goal-following and straight [default]
    avoid_speed: float = 0.02          # m/s, forward creep while turning away [default]
    avoid_omega: float = 1.5           # rad/s, turn-away rate [default]
    backoff_speed: float = 0.05        # m/s, reversing (A12 and after a put-down) [default]
    backoff_omega: float = 1.0         # rad/s, turn rate while backing off (A12) [default]
    steer_period_s: float = 3.0        # s a foraging goal heading is kept [default]
    steer_to_pucks: float = 1.0        # 1: head for the chosen sector's pucks; 0: its centre
    #                                    [default, revised]
    goal_reach_m: float = 0.05         # m from the pucks' centroid at which the robot stops
    #                                    re-aiming at it and keeps its heading [default]
    # navigator network (Farmer dynamics, docs/models.md §3)
    alpha: float = 20.0                # 1/s, network stimulation/suppression rate [default]
    beta: float = 60.0                 # 1/s, antigen stimulation rate [default]
    decay: float = 40.0                # 1/s, k_i, the same for every antibody [default]
    a_floor: float = -1.0              # A_lo, lowest concentration [default]
    a_ceiling: float = 3.0             # A_hi, highest concentration [default]
    n_substeps: float = 4.0            # Euler sub-steps per control step [default]
    w_clear: float = 0.8               # paratope weight of A11 on "clear" [default]
    s_obstacle: float = 1.5            # m_ij: go S_i / straight by avoid S_i [default]
    s_obstacle_adj: float = 0.75       # m_ij: go S_i by avoid of a neighbour sector [default]
    s_goal_straight: float = 0.75      # m_ij: straight by each go-toward antibody [default]
    # pick-up network
    p_alpha: float = 60.0              # 1/s [default]
    p_beta: float = 180.0              # 1/s [default]
    p_decay: float = 120.0             # 1/s [default]
    p_suppress: float = 1.5            # m_ij between any two of its antibodies [default]
    p_floor: float = 0.0               # A_lo of the pick-up network [default]
    # put-down manoeuvre (docs/models.md §1 rule 3)
    drop_backoff_s: float = 1.0        # s of reversing after a put-down [default]
    drop_turn_min_deg: float = 90.0    # deg, random turn after backing off [default]
    drop_turn_max_deg: float = 180.0   # deg [default]
    turn_tol_deg: float = 1.0          # deg, an on-the-spot turn ends within this [default]


def _nonneg(v: float) -> bool:
    return v >= 0


def _pos(v: float) -> bool:
    return v > 0


def _in(lo: float, hi: float):  # noqa: ANN202
    return lambda v: lo < v <= hi


_LIMITS = {  # field: (check, valid range)
    "cruise_speed": (_pos, "> 0 m/s (at most the robot's v_max)"),
    "avoid_speed": (_nonneg, ">= 0 m/s"),
    "avoid_omega": (_pos, "> 0 rad/s (at most omega_max)"),
    "backoff_speed": (_nonneg, ">= 0 m/s"),
    "backoff_omega": (_nonneg, ">= 0 rad/s"),
    "steer_period_s": (_pos, "> 0 s"),
    "goal_reach_m": (_nonneg, ">= 0 m"),
    "alpha": (_nonneg, ">= 0 1/s"),
    "beta": (_pos, "> 0 1/s"),
    "decay": (_nonneg, ">= 0 1/s"),
    "n_substeps": (_in(0.0, 1000.0), "a whole number in [1, 1000]"),
    "w_clear": (_nonneg, ">= 0"),
    "s_obstacle": (_nonneg, ">= 0"),
    "s_obstacle_adj": (_nonneg, ">= 0"),
    "s_goal_straight": (_nonneg, ">= 0"),
    "p_alpha": (_nonneg, ">= 0 1/s"),
    "p_beta": (_pos, "> 0 1/s"),
    "p_decay": (_nonneg, ">= 0 1/s"),
    "p_suppress": (_nonneg, ">= 0"),
    "drop_backoff_s": (_nonneg, ">= 0 s"),
    "turn_tol_deg": (_in(0.0, 45.0), "in (0, 45] deg"),
}


def check_fields(controller: str, p: NamedTuple, limits: dict) -> None:
    """Raise ValueError naming the first field outside its valid range."""
    for name, (ok, text) in limits.items():
        v = getattr(p, name)
        if not (isinstance(v, int | float) and math.isfinite(v) and ok(v)):
            raise ValueError(f"{controller}.{name} = {v!r}: must be {text}")


def validate(p: NamedTuple, controller: str = "immune") -> None:
    check_fields(controller, p, _LIMITS)
    if p.n_substeps != int(p.n_substeps):
        raise ValueError(f"{controller}.n_substeps = {p.n_substeps!r}: must be a whole number "
                         "in [1, 1000]")
    if not (math.isfinite(p.p_floor) and p.p_floor < p.a_ceiling):
        raise ValueError(f"{controller}.p_floor = {p.p_floor!r}: must be < a_ceiling "
                         f"({p.a_ceiling!r})")
    if not (math.isfinite(p.a_floor) and math.isfinite(p.a_ceiling) and p.a_floor < p.a_ceiling):
        raise ValueError(f"{controller}.a_floor = {p.a_floor!r}: must be < a_ceiling "
                         f"({p.a_ceiling!r})")
    if p.steer_to_pucks not in (0.0, 1.0):
        raise ValueError(f"{controller}.steer_to_pucks = {p.steer_to_pucks!r}: must be 0 (the "
                         "chosen sector's centre) or 1 (the bearing of its pucks)")
    if not 0 <= p.drop_turn_min_deg <= p.drop_turn_max_deg <= 180:
        raise ValueError(f"{controller}.drop_turn_min_deg = {p.drop_turn_min_deg!r}: must satisfy "
                         "0 <= drop_turn_min_deg <= drop_turn_max_deg <= 180 deg")


# ---- parameter indices (compile-time constants) --------------------------------------------
_CRUISE = field_index(Params, "cruise_speed")
_AVOID_V = field_index(Params, "avoid_speed")
_AVOID_W = field_index(Params, "avoid_omega")
_BACK_V = field_index(Params, "backoff_speed")
_BACK_W = field_index(Params, "backoff_omega")
_STEER = field_index(Params, "steer_period_s")
_TO_PUCKS = field_index(Params, "steer_to_pucks")
_REACH = field_index(Params, "goal_reach_m")
_ALPHA = field_index(Params, "alpha")
_BETA = field_index(Params, "beta")
_DECAY = field_index(Params, "decay")
_A_LO = field_index(Params, "a_floor")
_A_HI = field_index(Params, "a_ceiling")
_NSUB = field_index(Params, "n_substeps")
_P_ALPHA = field_index(Params, "p_alpha")
_P_BETA = field_index(Params, "p_beta")
_P_DECAY = field_index(Params, "p_decay")
_P_LO = field_index(Params, "p_floor")
_DROP_BACK = field_index(Params, "drop_backoff_s")
_DROP_MIN = field_index(Params, "drop_turn_min_deg")
_DROP_MAX = field_index(Params, "drop_turn_max_deg")
_TURN_TOL = field_index(Params, "turn_tol_deg")

# ---- antibodies and epitopes -----------------------------------------------------------------
AB_GO = 0           # A1..A5: go toward S_i (indices 0..4)
AB_AVOID = 5        # A6..A10: turn away from an obstacle in S_i (5..9)
AB_STRAIGHT = 10    # A11
AB_BACKOFF = 11     # A12
N_NAV = 12
EP_IR = 0
EP_GOAL = 5
EP_CLEAR = 10
EP_BOXED = 11
N_NAV_EPITOPES = 12

AB_PICK = 0
AB_DROP = 1
AB_IGNORE = 2
N_PICK = 3
N_PICK_EPITOPES = 3

# ---- memory layout ---------------------------------------------------------------------------
MEM_GOAL_HEADING = mo.MOTION_MEMORY        # world heading of the foraging goal
MEM_NEXT_STEER = mo.MOTION_MEMORY + 1      # step from which the detectors are read again
MEM_WINNER = mo.MOTION_MEMORY + 2          # navigator antibody acting last step
MEM_TURN_SIGN = mo.MOTION_MEMORY + 3       # side of the current avoidance episode (+1 left)
MEM_PICK_WINNER = mo.MOTION_MEMORY + 4     # pick-up antibody acting last step
MEM_GOAL_SECTOR = mo.MOTION_MEMORY + 5     # goal sector of this step (-1: none)
MEM_GOAL_BEARING = mo.MOTION_MEMORY + 6    # goal bearing relative to the heading (rad)
MEM_HAS_FGOAL = mo.MOTION_MEMORY + 7       # 1 if MEM_GOAL_HEADING holds a foraging goal
MEM_GOAL_X = mo.MOTION_MEMORY + 8          # world point of the foraging goal (steer_to_pucks)
MEM_GOAL_Y = mo.MOTION_MEMORY + 9
_SECTOR_STEP = mo.SECTOR_STEP
_D2R = math.pi / 180.0


def build_navigator(p: NamedTuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M (12, 12), P (12, 12), rank (12,)) of the navigator from the named weights."""
    M = np.zeros((N_NAV, N_NAV))
    P = np.zeros((N_NAV, N_NAV_EPITOPES))
    for i in range(5):
        P[AB_GO + i, EP_GOAL + i] = 1.0
        P[AB_AVOID + i, EP_IR + i] = 1.0
        M[AB_GO + i, AB_AVOID + i] = p.s_obstacle
        for j in (i - 1, i + 1):
            if 0 <= j < 5:
                M[AB_GO + i, AB_AVOID + j] = p.s_obstacle_adj
        M[AB_STRAIGHT, AB_GO + i] = p.s_goal_straight
    for j in (1, 2, 3):
        M[AB_STRAIGHT, AB_AVOID + j] = p.s_obstacle
    P[AB_STRAIGHT, EP_CLEAR] = p.w_clear
    P[AB_BACKOFF, EP_BOXED] = 1.0
    rank = np.zeros(N_NAV)
    rank[AB_BACKOFF] = 3.0
    rank[AB_AVOID:AB_AVOID + 5] = 2.0
    rank[AB_GO:AB_GO + 5] = 1.0
    return M, P, rank


def build_pickup(p: NamedTuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M (3, 3), P (3, 3), rank (3,)) of the pick-up network."""
    M = p.p_suppress * (1.0 - np.eye(N_PICK))
    P = np.eye(N_PICK)
    rank = np.array([1.0, 2.0, 0.0])  # ties: put down, then pick up, then ignore
    return M, P, rank


# the networks' blocks, with room for the non-zero entries of the designed matrices: every
# default weight is non-zero, so no other weights give more (write_network refuses more)
NAV = net.layout(N_NAV, N_NAV_EPITOPES, mo.MOTION_MEMORY + 10,
                 *net.capacity(*build_navigator(Params())[:2]))
PICK = net.layout(N_PICK, N_PICK_EPITOPES, NAV.end, *net.capacity(*build_pickup(Params())[:2]))
N_MEMORY = PICK.end


def init_memory(params: NamedTuple, n_robots: int, n_memory: int = N_MEMORY) -> np.ndarray:
    """Per-robot state: motion phase, goal heading, and both networks at the floor."""
    m = np.zeros((n_robots, n_memory))
    M, P, rank = build_navigator(params)
    Mp, Pp, rp = build_pickup(params)
    for r in range(n_robots):
        net.write_network(m[r], NAV, M, P, rank, params.a_floor)
        net.write_network(m[r], PICK, Mp, Pp, rp, params.p_floor)
    m[:, MEM_WINNER] = AB_STRAIGHT
    m[:, MEM_TURN_SIGN] = 1.0
    m[:, MEM_PICK_WINNER] = AB_IGNORE
    m[:, MEM_GOAL_SECTOR] = -1.0
    return m


# ---- the steps every immune variant composes ---------------------------------------------------

@njit(cache=True, _nrt=False, inline='always')
def goal_sense(obs, memory, params, step):
    """Goal sector (0..4, or -1) and bearing of this step into memory (docs/models.md §3, §6).

    Foraging: every ``steer_period_s`` (and after a put-down) the detectors choose
    a sector. With ``steer_to_pucks`` the goal is the centroid of that sector's
    pucks, a world point the robot re-aims at every step until it is within
    ``goal_reach_m`` of it (then it keeps its heading); else it is the world
    heading of the sector's centre.
    """
    theta = obs[OBS_THETA]
    if obs[OBS_HAS_GOAL] > 0.0:
        b = obs[OBS_GOAL_BEARING]
        memory[MEM_GOAL_BEARING] = b
        memory[MEM_GOAL_SECTOR] = mo.sector_of_bearing(b, _SECTOR_STEP)
        return
    to_pucks = params[_TO_PUCKS] != 0.0
    x = obs[OBS_X]
    y = obs[OBS_Y]
    if step >= memory[MEM_NEXT_STEER]:
        if obs[OBS_HOLDING] > 0.0:
            s = mo.sector_of_max(obs, OBS_CONC)
        else:
            s = mo.sector_of_min_nonzero(obs, OBS_CONC)
        if s >= 0:
            if to_pucks:
                heading = theta + obs[OBS_CONC_BEARING + s]
                gx, gy = mo.goal_point(x, y, theta, obs[OBS_CONC_BEARING + s],
                                       obs[OBS_CONC_DISTANCE + s])
                memory[MEM_GOAL_X] = gx
                memory[MEM_GOAL_Y] = gy
            else:
                heading = theta + mo.sector_centre(s, _SECTOR_STEP)
            memory[MEM_GOAL_HEADING] = wrap_angle(heading)
            memory[MEM_HAS_FGOAL] = 1.0
        else:
            memory[MEM_HAS_FGOAL] = 0.0
        memory[MEM_NEXT_STEER] = step + max(1, round(params[_STEER] / obs[OBS_DT]))
    if memory[MEM_HAS_FGOAL] == 0.0:
        memory[MEM_GOAL_SECTOR] = -1.0
        memory[MEM_GOAL_BEARING] = 0.0
        return
    if to_pucks:
        memory[MEM_GOAL_HEADING] = mo.pursue(memory[MEM_GOAL_X], memory[MEM_GOAL_Y], x, y,
                                             params[_REACH], memory[MEM_GOAL_HEADING])
    b = wrap_angle(memory[MEM_GOAL_HEADING] - theta)
    memory[MEM_GOAL_BEARING] = b
    memory[MEM_GOAL_SECTOR] = mo.sector_of_bearing(b, _SECTOR_STEP)


@njit(cache=True, _nrt=False, inline='always')
def nav_antigen(obs, memory):
    """The navigator's antigen g (obstacle epitope, goal epitope, clear, boxed)."""
    n_ir = 0.0
    for k in range(5):
        memory[NAV.g + EP_IR + k] = obs[OBS_IR + k]
        n_ir += obs[OBS_IR + k]
    net.one_hot(memory, NAV.g + EP_GOAL, 5, np.intp(memory[MEM_GOAL_SECTOR]))
    memory[NAV.g + EP_CLEAR] = 1.0 if n_ir == 0.0 else 0.0
    front = obs[OBS_IR + 1] + obs[OBS_IR + 2] + obs[OBS_IR + 3]
    boxed = front == 3.0 or (obs[OBS_BLOCKED] > 0.0 and front > 0.0)
    memory[NAV.g + EP_BOXED] = 1.0 if boxed else 0.0


@njit(cache=True, _nrt=False, inline='always')
def nav_select(memory, params, dt):
    """Integrate the navigator for one step; the acting antibody."""
    net.integrate(memory, NAV, params[_ALPHA], params[_BETA], params[_DECAY], dt,
                  np.intp(params[_NSUB]), params[_A_LO], params[_A_HI])
    return net.winner(memory, NAV, AB_STRAIGHT, params[_A_LO])


@njit(cache=True, _nrt=False, inline='always')
def nav_act(w, obs, memory, params, seed, robot, step, out):
    """Write the motion command of antibody w; starts an avoidance episode when needed."""
    theta = obs[OBS_THETA]
    if w >= AB_AVOID and memory[MEM_WINNER] < AB_AVOID:
        # a new avoidance episode: the free side, else a random side
        left = obs[OBS_IR] + obs[OBS_IR + 1]
        right = obs[OBS_IR + 3] + obs[OBS_IR + 4]
        if left > right:
            memory[MEM_TURN_SIGN] = -1.0
        elif right > left:
            memory[MEM_TURN_SIGN] = 1.0
        else:
            memory[MEM_TURN_SIGN] = 1.0 if rng.uniform(seed, STREAM, robot, step, 0) < 0.5 \
                else -1.0
    memory[MEM_WINNER] = w
    if w < AB_AVOID:
        out[CMD_MODE] = MODE_HEADING
        if params[_TO_PUCKS] != 0.0 and memory[MEM_HAS_FGOAL] != 0.0 \
                and w - AB_GO == memory[MEM_GOAL_SECTOR]:
            # toward the pucks: the held foraging heading itself, not its sector's centre
            out[CMD_HEADING] = memory[MEM_GOAL_HEADING]
        else:
            out[CMD_HEADING] = wrap_angle(theta + mo.sector_centre(w - AB_GO, _SECTOR_STEP))
        out[CMD_SPEED] = params[_CRUISE]
    elif w < AB_STRAIGHT:
        s = w - AB_AVOID
        if s < 2:
            sign = -1.0
        elif s > 2:
            sign = 1.0
        else:
            sign = memory[MEM_TURN_SIGN]
        out[CMD_MODE] = MODE_VELOCITY
        out[CMD_V] = params[_AVOID_V]
        out[CMD_OMEGA] = sign * params[_AVOID_W]
    elif w == AB_STRAIGHT:
        out[CMD_MODE] = MODE_VELOCITY
        out[CMD_V] = params[_CRUISE]
        out[CMD_OMEGA] = 0.0
    else:
        out[CMD_MODE] = MODE_VELOCITY
        out[CMD_V] = -params[_BACK_V]
        out[CMD_OMEGA] = memory[MEM_TURN_SIGN] * params[_BACK_W]


@njit(cache=True, _nrt=False, inline='always')
def pick_antigen(obs, memory):
    """The pick-up network's antigen: (empty & ahead, holding & ahead, nothing ahead)."""
    ahead = obs[OBS_PUCK_AHEAD] > 0.0
    holding = obs[OBS_HOLDING] > 0.0
    memory[PICK.g + AB_PICK] = 1.0 if ahead and not holding else 0.0
    memory[PICK.g + AB_DROP] = 1.0 if ahead and holding else 0.0
    memory[PICK.g + AB_IGNORE] = 0.0 if ahead else 1.0


@njit(cache=True, _nrt=False, inline='always')
def pick_select(memory, params, dt):
    net.integrate(memory, PICK, params[_P_ALPHA], params[_P_BETA], params[_P_DECAY], dt,
                  np.intp(params[_NSUB]), params[_P_LO], params[_A_HI])
    w = net.winner(memory, PICK, AB_IGNORE, params[_P_LO])
    memory[MEM_PICK_WINNER] = w
    return w


@njit(cache=True, _nrt=False, inline='always')
def finish(pw, obs, memory, params, seed, robot, step, out):
    """Grip command from the pick-up winner pw, the put-down manoeuvre, and the motion:
    the navigator's command already in ``out`` unless a manoeuvre is running."""
    theta = obs[OBS_THETA]
    holding = obs[OBS_HOLDING] > 0.0
    grip = GRIP_KEEP
    if obs[OBS_GRIP_EVENT] > 0.0 or (pw == AB_DROP and holding):
        grip = GRIP_DROP
        memory[MEM_NEXT_STEER] = 0.0
        mo.drop_back_off(memory, theta, obs[OBS_DT], rng.uniform(seed, STREAM, robot, step, 1),
                         rng.uniform(seed, STREAM, robot, step, 2), params[_DROP_BACK],
                         params[_DROP_MIN] * _D2R, params[_DROP_MAX] * _D2R)
    if memory[mo.MEM_PHASE] != mo.PHASE_CRUISE:
        mo.act(memory, obs, params[_CRUISE], params[_BACK_V], params[_TURN_TOL] * _D2R, out)
    elif pw == AB_PICK and not holding:
        grip = GRIP_PICK
    if memory[mo.MEM_PHASE] == mo.PHASE_CRUISE:
        memory[mo.MEM_TARGET] = theta
    mo.keep_grip(out, grip)


@njit(cache=True, _nrt=False, inline='always')
def request_senses(memory, step, out):
    """Ask for the concentration detectors only for a step that reads them: the goal
    sector is chosen again once ``MEM_NEXT_STEER`` is reached (or after a drop)."""
    mo.request_concentration(out, step, memory[MEM_NEXT_STEER])


@njit(DECIDE_SIG, cache=True, _nrt=False)
def decide(obs, memory, params, seed, robot, step, out):
    dt = obs[OBS_DT]
    goal_sense(obs, memory, params, step)
    nav_antigen(obs, memory)
    w = nav_select(memory, params, dt)
    nav_act(w, obs, memory, params, seed, robot, step, out)
    pick_antigen(obs, memory)
    pw = pick_select(memory, params, dt)
    finish(pw, obs, memory, params, seed, robot, step, out)
    request_senses(memory, step, out)


CONTROLLER = Controller(
    name="immune",
    description="idiotypic immune networks for navigation and pick-up/put-down (docs/models.md §3)",
    Params=Params,
    init_memory=init_memory,
    decide=decide,
    validate=validate,
    senses=frozenset({SENSE_CONCENTRATION}),   # reads no cluster ahead
)
