"""Episode conditions and held-out validation: ranges, determinism, clear errors."""

import numpy as np
import pytest

from legged import toy
from legged.conditions import Variation, check_variation, sample, with_variation
from legged.khepera import robot as R
from legged.validate import heldout_seeds, validate


def test_conditions_are_drawn_inside_their_ranges_reproducibly_and_vary_by_seed():
    v = Variation(sensor_noise=(0.02, 0.08), actuator_noise=(0.0, 0.1), friction=(0.5, 1.5),
                  mass=(0.8, 1.3), start_pose=0.5, duration=2.0)
    draws = [sample(v, s) for s in range(500)]
    assert sample(v, 7) == sample(v, 7)
    for name, (lo, hi) in (("sensor_noise", (0.02, 0.08)), ("actuator_noise", (0.0, 0.1)),
                           ("friction", (0.5, 1.5)), ("mass", (0.8, 1.3))):
        x = np.array([getattr(d, name) for d in draws])
        assert x.min() >= lo and x.max() < hi
        assert abs(x.mean() - (lo + hi) / 2) < 0.05 * (hi - lo) + 1e-12   # uniform
    fr = np.array([d.friction for d in draws])
    ms = np.array([d.mass for d in draws])
    assert abs(np.corrcoef(fr, ms)[0, 1]) < 0.15                     # independent draws
    assert all(d.start_pose == 0.5 and d.duration == 2.0 for d in draws)


def test_a_degenerate_range_gives_its_value_exactly():
    c = sample(Variation(sensor_noise=(0.05, 0.05)), 3)
    assert (c.sensor_noise, c.actuator_noise, c.friction, c.mass) == (0.05, 0.0, 1.0, 1.0)


@pytest.mark.parametrize("kw,msg", [
    (dict(sensor_noise=(0.1, 0.0)), "sensor_noise must have lo <= hi"),
    (dict(actuator_noise=(-0.1, 0.0)), "actuator_noise must be >= 0"),
    (dict(friction=(0.0, 1.0)), "friction multipliers must be > 0"),
    (dict(mass=0.5), "mass must be a \\(lo, hi\\) pair"),
    (dict(duration=0.0), "duration must be > 0"),
    (dict(start_pose=-1.0), "start_pose must be >= 0"),
])
def test_bad_variations_name_the_field(kw, msg):
    with pytest.raises(ValueError, match=msg):
        check_variation(Variation(**kw))


def test_with_variation_replaces_the_field_and_refuses_tasks_without_one():
    t = R.KheperaTask("outside")
    v = Variation(sensor_noise=(0.1, 0.2))
    assert with_variation(t, v).variation == v and with_variation(t, v).fitness == "outside"
    with pytest.raises(TypeError, match="no 'variation' field"):
        with_variation(toy.ToyTask(toy.target()), v)


def test_heldout_roots_give_disjoint_seeds():
    assert not set(heldout_seeds(7_000_000, 50)) & set(heldout_seeds(2008, 50))


def test_validate_averages_the_robot_report_under_the_heldout_variation():
    net = R.build_network()
    g = np.sin(np.arange(net.n_params))
    active = np.ones(11, bool)
    task = R.KheperaTask("explore", R.DEFAULT_PARAMS._replace(steps=50))
    seeds = heldout_seeds(5, 3)
    v = Variation(sensor_noise=(0.1, 0.1), duration=2.0)
    means, reports = validate("khepera", g, active, task, seeds, v, prefix="heldout_long")
    want = [R.fitness_of("explore", R.episode(g, active, task.params, s, v)) for s in seeds]
    assert [r["fitness"] for r in reports] == want
    assert means["heldout_long_fitness"] == pytest.approx(np.mean(want))
    assert all(r["steps"] == 100 for r in reports)                 # twice as long
    means_toy, _ = validate("toy", np.zeros(12), np.ones(3, bool), toy.ToyTask(toy.target()),
                            [1, 2])
    assert list(means_toy) == ["heldout_fitness"]
