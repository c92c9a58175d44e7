"""The immune family (and concentration) reach a pile at a wide bearing instead of missing it.

A pile of 7 pucks 0.25 m away at 72 deg to one side of the heading, one lone puck
far behind (so the pucks do not start as one cluster). With its goal at the pile's
centroid (``steer_to_pucks`` = 1) a robot scoops from the pile within a few seconds;
with the goal at the sector's centre (0, the former rule) each turn stops short of the
pile and the robot drives past it: no scoop for many seconds.
"""

import math

import pytest

import swarm
from swarm.controller import params_to_array
from swarm.run import World, own_memory, resolve_controller
from swarm.step import compiled_advance

#: the immune family, and concentration, which has the same switch
STEERING = ("immune", "immune_amygdala", "immune_amygdala_advisor", "concentration")
X0, Y0 = 0.75, 0.75


def pile_world(bearing_deg: float, dist: float) -> swarm.Scenario:
    b = math.radians(bearing_deg)
    cx, cy = X0 + dist * math.cos(b), Y0 + dist * math.sin(b)
    ring = [[cx + 0.031 * math.cos(k * math.pi / 3), cy + 0.031 * math.sin(k * math.pi / 3)]
            for k in range(6)]
    return swarm.scenario.build_scenario({
        "robots": {"count": 1, "start_poses": [[X0, Y0, 0.0]]},
        "pucks": {"layout": "custom", "positions": [[X0 - 0.6, Y0], [cx, cy]] + ring}})


def first_pickup_s(name: str, scen: swarm.Scenario, steer_to_pucks: float,
                   limit_s: float) -> float:
    """Time of the first scoop within ``limit_s`` (inf if none)."""
    ctrl = resolve_controller(name)
    params = ctrl.make_params(steer_to_pucks=steer_to_pucks)
    w = World(scen, 1, ctrl.senses)
    memory = own_memory(ctrl.init_memory(params, 1))
    cp = params_to_array(params)
    loop = compiled_advance(w.wp, w.robots, w.pucks, w.obst, w.pgrid, w.rgrid, w.scratch)
    for step in range(int(round(limit_s / w.wp.dt))):
        loop(ctrl.decide, step, 1, w.seed, w.wp, w.robots, w.pucks, w.obst, w.pgrid, w.rgrid,
             w.scratch, memory, cp, w.mask_ones)
        if w.scratch.events[0] > 0:   # pickups
            return (step + 1) * w.wp.dt
    return math.inf


@pytest.mark.parametrize("name", STEERING)
@pytest.mark.parametrize("bearing", [-72.0, 72.0, -85.0])
def test_the_family_reaches_a_pile_at_a_wide_bearing(name, bearing):
    t = first_pickup_s(name, pile_world(bearing, 0.25), 1.0, limit_s=20.0)
    # 0.25 m at 0.1 m/s after a turn of up to 85 deg: about 3 s (measured 2.1-2.8 s)
    assert t <= 5.0


@pytest.mark.parametrize("name", STEERING)
def test_the_sector_centre_rule_misses_that_pile(name):
    # the contrast that makes the test above mean something: the former rule, same world
    # (its first scoop comes after 15.7 s for the immune family, 38.4 s for concentration)
    assert first_pickup_s(name, pile_world(-72.0, 0.25), 0.0, limit_s=10.0) == math.inf
