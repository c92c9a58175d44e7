"""The amygdala's stimulation and relaxation laws by hand, and the rule parameters' limits
at their boundaries (a limit written as a strict inequality where it is inclusive, or the
other way round, is a silent change of what a user may run)."""

import math

import numpy as np
import pytest

from controllers import _amygdala as amy
from controllers import _motion as mo
from swarm import registry
from swarm.controller import (
    CMD_MODE,
    CMD_OMEGA,
    CMD_SIZE,
    CMD_V,
    MODE_VELOCITY,
    OBS_DT,
    OBS_OMEGA_MAX,
    OBS_SIZE,
    OBS_THETA,
)

W_OBSTACLE, W_BLOCKED, W_PROGRESS = 0.5, 0.3, 0.5


@pytest.mark.parametrize("n_ir, blocked, progress, expected", [
    (0.0, 0.0, 0.0, 0.0),          # in the open lack of progress does not count
    (2.0, 0.0, 0.4, 0.2 + 0.3),    # near an obstacle: 0.5 * 2/5 + 0.5 * (1 - 0.4)
    (0.0, 1.0, 1.5, 0.3),          # blocked, progress clipped to 1: only w_blocked
    (0.0, 1.0, 0.0, 0.3 + 0.5),    # blocked with no progress
    (5.0, 1.0, -1.0, 1.0),         # 0.5 + 0.3 + 0.5 = 1.3, clipped to 1
])
def test_navigation_stimulation_by_hand(n_ir, blocked, progress, expected):
    got = amy.nav_stimulation(n_ir, blocked, progress, W_OBSTACLE, W_BLOCKED, W_PROGRESS)
    assert got == pytest.approx(expected, abs=1e-15)


def test_relaxation_is_the_exact_solution_of_the_linear_law():
    # d g/dt = rise s (1 - g) - decay g with s = 1, rise 2, decay 1: g_inf = 2/3, rate 3
    kept = np.zeros((1, amy.RELAX_MEMORY))
    amy.init_relax(kept, 0)
    row = kept[0]
    g = amy.relax(0.2, 1.0, 2.0, 1.0, 0.5, row, 0)
    assert g == pytest.approx(2 / 3 + (0.2 - 2 / 3) * math.exp(-1.5), rel=1e-14)
    assert tuple(row) == (-1.5, math.exp(-1.5))                  # the factor kept
    assert amy.relax(0.2, 1.0, 2.0, 1.0, 0.5, row, 0) == g      # and used again:
    row[1] = 0.5                      # a kept factor for the same exponent is not retaken
    assert amy.relax(0.2, 1.0, 2.0, 1.0, 0.5, row, 0) == pytest.approx(2 / 3 + (0.2 - 2 / 3) * 0.5)
    row[1] = math.exp(-1.5)
    # another exponent takes the exponential again (s = 0: decay alone, rate 1)
    assert amy.relax(0.5, 0.0, 2.0, 1.0, 0.5, row, 0) == 0.5 * math.exp(-0.5)
    assert amy.relax(0.4, 0.0, 2.0, 0.0, 10.0, row, 0) == 0.4    # no rise, no decay: held


@pytest.mark.parametrize("name", ["random_walk", "concentration"])
def test_the_put_down_turn_limits_are_inclusive(name):
    make = registry.get(name).make_params
    make(drop_turn_min_deg=0.0, drop_turn_max_deg=0.0)       # no turn: allowed
    make(drop_turn_min_deg=180.0, drop_turn_max_deg=180.0)   # a half turn: allowed
    for bad in ({"drop_turn_min_deg": -1.0}, {"drop_turn_max_deg": 181.0},
                {"drop_turn_min_deg": 120.0, "drop_turn_max_deg": 90.0}):
        with pytest.raises(ValueError, match="drop_turn"):
            make(**bad)


@pytest.mark.parametrize("backoff_s, reversing_steps", [(0.0, 0), (0.04, 0), (0.3, 3), (1.0, 10)])
def test_a_put_down_reverses_for_round_backoff_over_dt_steps_then_turns(backoff_s,
                                                                       reversing_steps):
    memory = np.zeros(mo.MOTION_MEMORY + 4)
    obs = np.zeros(OBS_SIZE)
    obs[OBS_THETA], obs[OBS_DT], obs[OBS_OMEGA_MAX] = 0.3, 0.1, 2.0
    # u_sign 0.2 < 0.5: to the left, by 90 + (180 - 90) * 0.25 = 112.5 deg
    mo.drop_back_off(memory, 0.3, 0.1, 0.25, 0.2, backoff_s, math.pi / 2, math.pi)
    assert memory[mo.MEM_AFTER] == pytest.approx(0.3 + math.radians(112.5))
    out = np.zeros(CMD_SIZE)
    reversing = 0
    for _ in range(reversing_steps + 1):
        mo.act(memory, obs, 0.1, 0.05, math.radians(1.0), out)
        if out[CMD_MODE] == MODE_VELOCITY and out[CMD_V] < 0.0:
            reversing += 1
    assert reversing == reversing_steps
    # the step after the reversing ones turns on the spot, to the left, at full rate
    assert out[CMD_MODE] == MODE_VELOCITY and out[CMD_V] == 0.0 and out[CMD_OMEGA] == 2.0
