"""Whole runs: navigation statistics and the canonical foraging task."""

import numpy as np
import pytest
from scipy.stats import fisher_exact

import swarm
from studies.navigation import environment

U_TRAP_SEEDS = list(range(12))      # fixed list; tuning used seeds 1000-1019


def test_amygdala_navigator_escapes_the_u_trap_more_often():
    scen = swarm.apply_overrides(environment("nav_u_trap"), ["time.limit_s=240"])
    reached = {}
    for nav in ("immune", "immune_amygdala"):
        reached[nav] = sum(swarm.run(scen, nav, seed=s).goal_reached for s in U_TRAP_SEEDS)
    n = len(U_TRAP_SEEDS)
    table = [[reached["immune_amygdala"], n - reached["immune_amygdala"]],
             [reached["immune"], n - reached["immune"]]]
    _, p = fisher_exact(table, alternative="greater")
    assert reached["immune_amygdala"] > reached["immune"]
    assert p < 0.01, (reached, p)


@pytest.mark.parametrize("env", ["nav_scattered", "nav_wall_gap", "nav_u_trap"])
def test_navigation_environments_load_with_one_robot_a_goal_and_no_pucks(env):
    scen = environment(env)
    assert scen.robots.count == 1 and scen.robots.start_poses is not None
    assert scen.goal is not None and scen.obstacles
    assert scen.pucks.layout == "custom" and not scen.pucks.positions
    res = swarm.run(swarm.apply_overrides(scen, ["time.limit_s=5"]), "immune_amygdala", seed=0)
    assert res.path_length[0] > 0.0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["concentration", "immune", "immune_amygdala",
                                  "immune_amygdala_advisor"])
def test_controller_completes_the_canonical_task_in_most_runs(name):
    # within a simulated day: the 30-run study (docs/results/compare_controllers) finds
    # concentration and the immune navigators done within 8 h in 24-25 of 30 runs
    day = swarm.apply_overrides(swarm.canonical_scenario(), ["time.limit_s=86400"])
    done = [not swarm.run(day, name, seed=s).censored for s in (0, 1, 2)]
    assert sum(done) >= 2, done


def test_same_seed_same_run():
    scen = swarm.apply_overrides(swarm.canonical_scenario(), ["time.limit_s=300"])
    a = swarm.run(scen, "immune_amygdala_advisor", seed=9)
    b = swarm.run(scen, "immune_amygdala_advisor", seed=9)
    np.testing.assert_array_equal(a.records.puck_xy, b.records.puck_xy)
    np.testing.assert_array_equal(a.records.robot_xy, b.records.robot_xy)


def test_the_pickup_networks_suppression_weight_changes_no_run():
    """K = M^T - M cancels the pick-up network's symmetric suppression (docs/models.md
    §3): runs with any p_suppress are the same run, while a weight of the navigator's
    asymmetric matrix changes it."""
    scen = swarm.apply_overrides(swarm.canonical_scenario(), ["time.limit_s=1800"])

    def trace(**params):
        r = swarm.run(scen, "immune_amygdala_advisor", seed=3, controller_params=params)
        return r.records.robot_xy, r.records.puck_xy

    base = trace()
    for p_suppress in (0.0, 5.0):
        for got, want in zip(trace(p_suppress=p_suppress), base, strict=True):
            np.testing.assert_array_equal(got, want)
    assert not np.array_equal(trace(s_obstacle=1.0)[0], base[0])
