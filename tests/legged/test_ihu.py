"""IHU networks: layout and the forward step against hand computation."""

import math

import numpy as np
import pytest

from legged.ihu import Connection, Module, build_network


def _net():
    return build_network(
        [Module("ir", "sensor"), Module("m", "actuator"), Module("g", "actuator")],
        [Connection("ir", "m"), Connection("g", "m"), Connection("m", "ir")])


def test_parameters_are_laid_out_modules_first_then_connections():
    net = _net()
    assert net.n_params == 3 * 3 + 3
    assert net.slices["ir"] == slice(0, 3)
    assert net.slices["g"] == slice(6, 9)
    assert net.slices["ir->m"] == slice(9, 10)
    assert net.slices["m->ir"] == slice(11, 12)


def test_forward_step_matches_a_hand_computation():
    net = _net()
    p = np.array([0.5, -0.3, 0.1,      # ir: w_own, w_ii, b
                  1.2, 0.4, -0.2,      # m
                  -0.7, 0.9, 0.05,     # g
                  0.8, -1.5, 2.0])     # ir->m, g->m, m->ir
    x = np.array([0.6, 0.25, -1.0])
    y0 = np.array([0.2, -0.4, 0.7])
    want_ir = math.tanh(0.5 * 0.6 + 2.0 * -0.4 + -0.3 * 0.2 + 0.1)
    want_m = math.tanh(1.2 * 0.25 + 0.8 * 0.2 + -1.5 * 0.7 + 0.4 * -0.4 - 0.2)
    want_g = math.tanh(-0.7 * -1.0 + 0.9 * 0.7 + 0.05)
    y = net.step(p, x, y0)
    assert y == pytest.approx([want_ir, want_m, want_g], abs=1e-15)


def test_inactive_modules_output_zero_and_are_not_heard():
    net = _net()
    p = np.full(net.n_params, 0.5)
    y = net.step(p, np.ones(3), np.zeros(3), np.array([True, True, False]))
    assert y[2] == 0.0
    assert y[1] == pytest.approx(math.tanh(0.5 * 1 + 0.5))


@pytest.mark.parametrize("modules,connections,msg", [
    ([Module("a", "sensor"), Module("a", "actuator")], [], "duplicate module"),
    ([Module("a", "motor")], [], "kind"),
    ([Module("a", "sensor", "relu")], [], "type"),
    ([Module("a", "sensor")], [Connection("a", "b")], "unknown module 'b'"),
    ([Module("a", "sensor")], [Connection("a", "a")], "own recurrence"),
    ([Module("a", "sensor"), Module("b", "sensor")],
     [Connection("a", "b"), Connection("a", "b")], "duplicate connection"),
])
def test_bad_networks_are_refused_with_a_clear_message(modules, connections, msg):
    with pytest.raises(ValueError, match=msg):
        build_network(modules, connections)
