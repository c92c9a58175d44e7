"""Puck ahead: measured from the gripper point, and swept over the last move."""

import math

import numpy as np
import pytest

import swarm
from swarm.controller import CMD_SIZE, MODE_VELOCITY, OBS_CLUSTER_AHEAD, OBS_PUCK_AHEAD
from tests.swarm.worlds import world

R, r = 0.036, 0.015
G = R + r                    # gripper point
FAR = G + 2 * r              # one puck diameter beyond it
TAN = math.tan(math.radians(30.0))


def velocity(v, w):
    c = np.zeros((1, CMD_SIZE))
    c[0, :3] = MODE_VELOCITY, v, w
    return c


@pytest.mark.parametrize("xr, yr, ahead", [
    (R + 0.005, 0.0, 0),              # beyond the body edge but short of the gripper point
    (G + 0.001, 0.0, 1), (FAR - 0.001, 0.0, 1), (FAR + 0.001, 0.0, 0),
    (G + 0.02, (G + 0.02) * TAN - 1e-4, 1), (G + 0.02, (G + 0.02) * TAN + 1e-4, 0),
    (G + 0.02, -(G + 0.02) * TAN + 1e-4, 1), (G + 0.02, -(G + 0.02) * TAN - 1e-4, 0),
])
def test_the_zone_starts_at_the_gripper_point(xr, yr, ahead):
    th = 0.4
    c, s = math.cos(th), math.sin(th)
    p = (0.7 + c * xr - s * yr, 0.6 + s * xr + c * yr)
    assert world([(0.7, 0.6, th)], [p]).sense()[0, OBS_PUCK_AHEAD] == ahead


def test_a_puck_the_zone_passed_over_on_a_long_straight_step_is_ahead():
    # a 3 cm step; the puck was 1 cm beyond the gripper point and now lies 2 cm inside it
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.01, 0.5)], time={"dt": 0.3})
    w.act(velocity(0.1, 0.0))
    obs = w.sense()[0]
    assert w.pucks.holder[0] == -1 and obs[OBS_PUCK_AHEAD] == 1
    assert obs[OBS_CLUSTER_AHEAD] == 1
    w.act(velocity(0.1, 0.0))          # the next move does not pass it again
    assert w.sense()[0, OBS_PUCK_AHEAD] == 0


def test_a_puck_beside_the_swept_zone_is_not_ahead():
    y = 0.5 + (G + 0.01) * TAN + 0.002   # wider than the zone at every point it passed
    w = world([(0.5, 0.5, 0.0)], [(0.5 + G + 0.01, y)], time={"dt": 0.3})
    w.act(velocity(0.1, 0.0))
    assert w.sense()[0, OBS_PUCK_AHEAD] == 0


def test_a_turn_on_the_spot_sweeps_the_zone_across_a_puck():
    # bearing +45 deg at G + r from the centre; a turn of 1.6 rad takes it to -46.7 deg:
    # outside the cone at both ends, inside it half-way
    d, b = G + r, math.radians(45.0)
    w = world([(0.5, 0.5, 0.0)], [(0.5 + d * math.cos(b), 0.5 + d * math.sin(b))],
              time={"dt": 0.8})
    assert w.sense()[0, OBS_PUCK_AHEAD] == 0
    w.act(velocity(0.0, 2.0))
    assert w.sense()[0, OBS_PUCK_AHEAD] == 1
    # the same turn in two halves at a finer step sees it at the half-way pose
    w = world([(0.5, 0.5, 0.0)], [(0.5 + d * math.cos(b), 0.5 + d * math.sin(b))],
              time={"dt": 0.4})
    w.act(velocity(0.0, 2.0))
    assert w.sense()[0, OBS_PUCK_AHEAD] == 1


@pytest.mark.parametrize("xr, ahead", [
    (1 / 32 + 1 / 128, 1), (1 / 32 + 3 / 128, 1),                    # on the near, far edge
    (1 / 32 + 1 / 128 - 2 ** -20, 0), (1 / 32 + 3 / 128 + 2 ** -20, 0),  # a hair outside
])
def test_the_zone_includes_its_near_and_far_edges(xr, ahead):
    # dyadic sizes (R = 1/32 m, r = 1/128 m, the zone one diameter deep) and heading 0 make
    # every robot-frame coordinate exact, so a puck lies exactly on an edge
    s = swarm.scenario.build_scenario({
        "robots": {"count": 1, "start_poses": [[0.5, 0.5, 0.0]], "radius": 1 / 32},
        "pucks": {"layout": "custom", "positions": [[0.5 + xr, 0.5]], "radius": 1 / 128},
        "gripper": {"ahead_reach": 1.0}})
    assert swarm.World(s, seed=1).sense()[0, OBS_PUCK_AHEAD] == ahead
