"""Hand-built situations: each asserts the choice docs/models.md prescribes."""

import math

import pytest

from controllers import _motion as mo
from controllers import immune
from controllers import immune_amygdala as ia
from controllers import immune_amygdala_advisor as iaa
from swarm import registry
from swarm.controller import (
    CMD_GRIP,
    CMD_HEADING,
    CMD_MODE,
    CMD_OMEGA,
    CMD_SENSE,
    GRIP_DROP,
    MODE_HEADING,
    MODE_VELOCITY,
    SENSE_BIT_CONCENTRATION,
)
from tests.controllers.conftest import Driver, make_obs

S = math.radians(36.0)  # sector step


def test_concentration_heads_for_max_sector_when_holding():
    d = Driver(registry.get("concentration"))
    out = d.feed(make_obs(conc=(0.1, 0.1, 0.1, 0.6, 0.1), holding=1, theta=0.3))
    assert out[CMD_MODE] == MODE_HEADING
    assert out[CMD_HEADING] == pytest.approx(0.3 - S)          # S4, -36 deg


def test_concentration_heads_for_min_nonzero_sector_when_empty():
    d = Driver(registry.get("concentration"))
    out = d.feed(make_obs(conc=(0.3, 0.0, 0.3, 0.3, 0.1), holding=0, theta=-0.2))
    assert out[CMD_MODE] == MODE_HEADING
    assert out[CMD_HEADING] == pytest.approx(-0.2 - 2 * S)     # S5 (0.1); S2's 0 is ignored


def test_concentration_keeps_the_chosen_heading_for_the_steer_period():
    d = Driver(registry.get("concentration"), steer_period_s=2.0)
    d.feed(make_obs(conc=(0.6, 0.1, 0.1, 0.1, 0.1), holding=1, theta=0.0))
    out = d.feed(make_obs(conc=(0.1, 0.1, 0.1, 0.1, 0.6), holding=1, theta=0.0), n=10)
    assert out[CMD_HEADING] == pytest.approx(2 * S)            # still S1's heading after 1 s
    out = d.feed(make_obs(conc=(0.1, 0.1, 0.1, 0.1, 0.6), holding=1, theta=0.0), n=15)
    assert out[CMD_HEADING] == pytest.approx(-2 * S)           # re-read after 2 s


def test_concentration_asks_for_the_detectors_only_for_a_step_that_reads_them():
    # it reads them while cruising once its steering time has come (rule 4), at once after
    # a put-down; backing off and turning first, it asks for nothing meanwhile
    d = Driver(registry.get("concentration"), steer_period_s=2.0)       # 20 steps
    empty = make_obs(conc=(0.6, 0.1, 0.1, 0.1, 0.1), holding=0)
    assert d.feed(empty)[CMD_SENSE] == 0.0           # step 0 steered: next read at step 20
    assert d.feed(empty, n=18)[CMD_SENSE] == 0.0     # after step 18: step 19 reads nothing
    assert d.feed(empty)[CMD_SENSE] == SENSE_BIT_CONCENTRATION   # after 19: step 20 reads
    assert d.feed(empty)[CMD_SENSE] == 0.0           # step 20 steered again
    out = d.feed(make_obs(holding=1, ahead=1))       # rule 3: put down, back off, turn
    assert out[CMD_GRIP] == GRIP_DROP
    phases = []
    while d.memory[mo.MEM_PHASE] != mo.PHASE_CRUISE:
        phases.append(d.memory[mo.MEM_PHASE])
        assert out[CMD_SENSE] == 0.0                 # the next step reads nothing
        # the robot turns on the spot: let the next observation show the target reached
        theta = d.memory[mo.MEM_TARGET] if phases[-1] == mo.PHASE_TURN else 0.0
        out = d.feed(make_obs(conc=(0.1, 0.1, 0.6, 0.1, 0.1), theta=theta))
        assert len(phases) < 100
    assert mo.PHASE_BACKOFF in phases and mo.PHASE_TURN in phases
    assert out[CMD_SENSE] == SENSE_BIT_CONCENTRATION  # cruising again: the next step reads


def test_immune_navigator_follows_the_goal_in_open_space():
    d = Driver(immune.CONTROLLER)
    out = d.feed(make_obs(goal_bearing=0.6, theta=1.0), n=15)   # goal in S2
    assert d.memory[immune.MEM_WINNER] == immune.AB_GO + 1
    assert out[CMD_MODE] == MODE_HEADING
    assert out[CMD_HEADING] == pytest.approx(1.0 + S)


def test_immune_navigator_avoids_an_obstacle_ahead():
    d = Driver(immune.CONTROLLER)
    d.feed(make_obs(goal_bearing=0.0), n=15)                    # goal-following established
    assert d.memory[immune.MEM_WINNER] == immune.AB_GO + 2
    out = d.feed(make_obs(ir=(0, 0, 1, 0, 0), goal_bearing=0.0), n=3)
    assert d.memory[immune.MEM_WINNER] == immune.AB_AVOID + 2
    assert out[CMD_MODE] == MODE_VELOCITY and out[CMD_OMEGA] != 0.0
    out = d.feed(make_obs(ir=(1, 1, 0, 0, 0), goal_bearing=0.0), n=5)   # obstacle on the left
    assert d.ctrl.Params is immune.Params
    assert d.memory[immune.MEM_WINNER] in (immune.AB_AVOID, immune.AB_AVOID + 1)
    assert out[CMD_OMEGA] < 0.0                                 # turns right, away from it


def test_immune_forages_toward_cmax_when_holding():
    d = Driver(immune.CONTROLLER)
    out = d.feed(make_obs(conc=(0.7, 0.1, 0.1, 0.05, 0.05), holding=1), n=15)
    assert d.memory[immune.MEM_WINNER] == immune.AB_GO + 0
    assert out[CMD_HEADING] == pytest.approx(2 * S)


def test_immune_heads_for_the_pucks_of_the_chosen_sector_not_its_centre():
    # S1's pucks lie 0.5 m away at 85 deg (S1 spans 54-90 deg); the robot stands still
    bearings = (math.radians(85.0), S, 0.0, -S, -2 * S)
    obs = make_obs(conc=(0.7, 0.1, 0.1, 0.05, 0.05), holding=1, theta=0.2, bearings=bearings,
                   xy=(0.4, 0.3))
    d = Driver(immune.CONTROLLER)
    out = d.feed(obs, n=15)
    goal = 0.2 + math.radians(85.0)
    assert d.memory[immune.MEM_GOAL_X] == pytest.approx(0.4 + 0.5 * math.cos(goal))
    assert d.memory[immune.MEM_GOAL_Y] == pytest.approx(0.3 + 0.5 * math.sin(goal))
    assert d.memory[immune.MEM_WINNER] == immune.AB_GO + 0
    assert out[CMD_HEADING] == pytest.approx(goal)
    # the former rule: S1's centre, 72 deg
    d = Driver(immune.CONTROLLER, steer_to_pucks=0.0)
    out = d.feed(obs, n=15)
    assert out[CMD_HEADING] == pytest.approx(0.2 + 2 * S)


def test_immune_re_aims_at_the_goal_point_as_it_moves_until_within_reach():
    d = Driver(immune.CONTROLLER, steer_period_s=100.0)
    d.feed(make_obs(conc=(0, 0, 1, 0, 0), bearings=(0, 0, 0.1, 0, 0), distance=0.4), n=1)
    gx, gy = d.memory[immune.MEM_GOAL_X], d.memory[immune.MEM_GOAL_Y]
    assert (gx, gy) == pytest.approx((0.4 * math.cos(0.1), 0.4 * math.sin(0.1)))
    # the robot has moved to (0.2, -0.1): the goal now lies at atan2(gy + 0.1, gx - 0.2)
    d.feed(make_obs(xy=(0.2, -0.1)), n=1)
    assert d.memory[immune.MEM_GOAL_HEADING] == pytest.approx(math.atan2(gy + 0.1, gx - 0.2))
    # within goal_reach_m of the point the heading is kept
    kept = d.memory[immune.MEM_GOAL_HEADING]
    d.feed(make_obs(xy=(gx - 0.01, gy + 0.02)), n=1)
    assert d.memory[immune.MEM_GOAL_HEADING] == kept


def test_concentration_can_head_for_the_pucks_bearing():
    bearings = (0.0, 0.0, 0.0, math.radians(-50.0), 0.0)
    obs = make_obs(conc=(0.1, 0.1, 0.1, 0.6, 0.1), holding=1, theta=0.3, bearings=bearings)
    out = Driver(registry.get("concentration"), steer_to_pucks=1.0).feed(obs)
    assert out[CMD_HEADING] == pytest.approx(0.3 - math.radians(50.0))
    out = Driver(registry.get("concentration")).feed(obs)      # default: the sector's centre
    assert out[CMD_HEADING] == pytest.approx(0.3 - S)


@pytest.mark.parametrize("name", ["concentration", "immune", "immune_amygdala_advisor"])
@pytest.mark.parametrize("bad", [0.5, -1.0, float("nan")])
def test_steer_to_pucks_must_be_0_or_1(name, bad):
    with pytest.raises(ValueError, match="steer_to_pucks.*must be 0"):
        registry.get(name).make_params(steer_to_pucks=bad)


def test_frustration_rises_when_boxed_in_and_decays_in_the_open():
    d = Driver(ia.CONTROLLER)
    p = d.params
    boxed = make_obs(ir=(0, 1, 1, 1, 0), blocked=1, goal_bearing=0.0, v=0.0)
    levels = []
    for _ in range(10):
        d.feed(boxed, n=10)
        levels.append(d.memory[ia.MEM_GAMMA_NAV])
    assert all(b > a for a, b in zip(levels, levels[1:], strict=False))
    # s = 1 here, so gamma(t) = rise/(rise + decay) (1 - exp(-(rise + decay) t)), t = 10 s
    lam = p.gamma_rise + p.gamma_decay
    assert levels[-1] == pytest.approx(p.gamma_rise / lam * (1 - math.exp(-lam * 10.0)),
                                       rel=1e-6)
    assert levels[-1] > p.gamma_high
    assert d.memory[immune.NAV.gain + immune.AB_GO] == pytest.approx(-levels[-1])  # reversed
    g0 = levels[-1]
    d.feed(make_obs(goal_bearing=0.0, v=0.1), n=100)            # open space, heading to the goal
    assert d.memory[ia.MEM_GAMMA_NAV] == pytest.approx(g0 * math.exp(-p.gamma_decay * 10.0),
                                                       rel=1e-6)


def _carry_and_meet(d, cluster, n=4):
    """Feed 'holding, puck ahead with `cluster` pucks near it' and report any put-down."""
    dropped = False
    for _ in range(n):
        out = d.feed(make_obs(holding=1, ahead=1, cluster=cluster))
        dropped |= out[CMD_GRIP] == GRIP_DROP
    return dropped


def test_plain_pickup_network_drops_at_any_puck_ahead():
    assert _carry_and_meet(Driver(immune.CONTROLLER), cluster=1)


def test_advisor_keeps_its_puck_at_a_single_puck():
    d = Driver(iaa.CONTROLLER)
    assert not _carry_and_meet(d, cluster=1, n=20)
    assert d.memory[iaa.MEM_ADVICE] == 1


def test_advisor_puts_down_at_a_large_cluster():
    d = Driver(iaa.CONTROLLER)
    assert _carry_and_meet(d, cluster=6)


def test_advisor_puts_down_anyway_once_frustration_is_high():
    d = Driver(iaa.CONTROLLER)
    p = d.params
    t_high = -math.log(1 - p.pick_high) / p.pick_rise          # carrying time to reach pick_high
    d.feed(make_obs(holding=1), n=int(t_high / 0.1) - 20)       # just below: still keeps
    assert not _carry_and_meet(d, cluster=1, n=5)
    d.feed(make_obs(holding=1), n=40)
    assert d.memory[iaa.MEM_GAMMA_PICK] >= p.pick_high
    assert _carry_and_meet(d, cluster=1)
