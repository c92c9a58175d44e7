"""The sensitivity study's mechanism trace, on hand-built worlds."""

from studies import sensitivity
from swarm.scenario import Scenario, apply_overrides


def _two_puck_pile(limit_s: float = 3.0) -> Scenario:
    # one robot heading east at x = 0.30; a pile of two touching pucks on its path
    return apply_overrides(Scenario(), [
        "robots.count=1", "robots.start_poses=[[0.30, 0.75, 0.0]]", "pucks.layout='custom'",
        "pucks.positions=[[0.40, 0.75], [0.43, 0.75]]", f"time.limit_s={limit_s}"])


def test_a_puck_taken_from_a_pile_and_put_back_on_it_counts_as_re_dropped():
    # the gripper point (R + r = 0.051 m ahead) reaches the first puck after ~0.5 s; the
    # second puck is then within one diameter ahead, so the robot puts the first one
    # down again at once, 0.03 m from its mate: the same pile
    m = sensitivity.trace_mechanism(_two_puck_pile(), "random_walk", 1, None, 3.0 / 3600.0)
    assert (m.pickups, m.from_cluster, m.redropped_same, m.drops) == (1, 1, 1, 1)


def test_chunked_trace_equals_the_step_by_step_trace():
    scen = apply_overrides(Scenario(), ["time.limit_s=1200.0"])
    hours = 1200.0 / 3600.0
    by_chunk = sensitivity.trace_mechanism(scen, "random_walk", 7, None, hours)
    by_step = sensitivity.trace_mechanism(scen, "random_walk", 7, None, hours,
                                          chunk_s=scen.time.dt)
    assert by_chunk == by_step and by_step.pickups > 0
