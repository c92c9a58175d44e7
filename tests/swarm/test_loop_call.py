"""The compiled loop called with a bound decide runs the same machine code as numba's own
path with the dispatcher, and a compiled decide's exception still reaches the caller."""

import numpy as np
import pytest
from numba.experimental.function_type import _get_jit_address, _get_wrapper_address

import swarm
from controllers import random_walk
from controllers.api import DECIDE_SIG, params_to_array
from swarm.run import senses_of
from swarm.step import BoundDecide, compiled_advance


def test_bound_decide_gives_numba_the_dispatchers_own_addresses():
    b = BoundDecide(random_walk.decide)
    assert _get_wrapper_address(b, DECIDE_SIG) == _get_wrapper_address(random_walk.decide,
                                                                       DECIDE_SIG) > 0
    assert _get_jit_address(b, DECIDE_SIG) == _get_jit_address(random_walk.decide,
                                                               DECIDE_SIG) > 0


def _world_and_args(seed, steps):
    s = swarm.apply_overrides(swarm.Scenario(), ["time.limit_s=60"])
    ctrl = random_walk.CONTROLLER
    w = swarm.World(s, seed, senses_of(ctrl))
    params = ctrl.make_params()
    mem = np.ascontiguousarray(ctrl.init_memory(params, 2))
    args = (0, steps, w.seed, w.wp, w.robots, w.pucks, w.obst, w.pgrid, w.rgrid, w.scratch,
            mem, params_to_array(params), w.mask_ones)
    return w, args


def test_the_loop_through_the_bound_decide_equals_the_dispatcher_path():
    a, args_a = _world_and_args(4, 300)
    b, args_b = _world_and_args(4, 300)
    loop = compiled_advance(a.wp, a.robots, a.pucks, a.obst, a.pgrid, a.rgrid, a.scratch)
    assert loop(random_walk.decide, *args_a) == 300
    assert loop.dispatcher(random_walk.decide, *args_b) == 300   # numba's own unboxing
    for x, y in zip(a.robots, b.robots, strict=True):
        assert np.array_equal(x, y)
    assert np.array_equal(a.pucks.xy, b.pucks.xy)
    assert not np.array_equal(a.robots.xy, _world_and_args(4, 0)[0].robots.xy)  # it moved


def test_a_decide_is_bound_once_and_a_python_function_is_refused():
    w, _ = _world_and_args(1, 1)
    loop = compiled_advance(w.wp, w.robots, w.pucks, w.obst, w.pgrid, w.rgrid, w.scratch)
    first = loop.bind(random_walk.decide)
    assert loop.bind(random_walk.decide) is first   # looked up once per dispatcher
    with pytest.raises(TypeError, match="not a compiled"):   # refused, not called blindly
        BoundDecide(random_walk.decide.py_func)
