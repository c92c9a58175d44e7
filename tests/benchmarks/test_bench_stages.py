"""The per-stage profiler's timing copy of the loop runs the same world as the engine's loop,
and charges every stage a share of the time."""

import numpy as np

import swarm
from benchmarks import bench_stages
from benchmarks.bench_scale import resolve
from swarm.run import senses_of


def test_the_timing_loop_gives_the_production_loops_world_and_times_every_stage():
    ctrl, params = resolve("immune_amygdala_advisor")   # reads concentration: every stage works
    scen = bench_stages.scale_scenario(10)
    timed = swarm.World(scen, 3, senses_of(ctrl))
    plain = swarm.World(scen, 3, senses_of(ctrl))
    ticks = np.zeros(bench_stages.N_STAGES, np.int64)
    wall, cpu, tsc = bench_stages.drive(timed, ctrl, params, 400, 5, ticks)
    bench_stages.drive(plain, ctrl, params, 400, 5, None)
    for a, b in zip(timed.robots + timed.pucks, plain.robots + plain.pucks, strict=True):
        assert np.array_equal(a, b)
    assert not np.array_equal(timed.robots.xy, swarm.World(scen, 3).robots.xy)  # it moved
    assert (ticks > 0).all()
    # the stages' ticks are part of the loop's ticks (the rest: the loop's own bookkeeping)
    assert ticks.sum() <= tsc
    assert ticks.sum() > 0.5 * tsc
    assert 0.0 < cpu and 0.0 < wall
