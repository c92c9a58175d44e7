"""The RL environments: the PettingZoo and Gymnasium API checkers, seeding, identity with
``swarm.run``, rewards and terminations."""

import subprocess
import sys
import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

import gymnasium  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import parallel_api_test  # noqa: E402

import swarm  # noqa: E402
from controllers import random_walk  # noqa: E402
from swarm.batch import as_batch  # noqa: E402
from swarm.controller import CMD_SIZE, params_to_array  # noqa: E402
from swarm.envs import ENV_ID, ForagingEnv, ForagingParallelEnv  # noqa: E402

SMALL = swarm.apply_overrides(swarm.Scenario(), ["robots.count=3"])
TINY = swarm.apply_overrides(swarm.canonical_scenario(), [
    "arena.width=0.5", "arena.height=0.5", "pucks.grid_rows=2", "pucks.grid_cols=2"])


def test_importing_swarm_does_not_import_the_rl_libraries():
    code = ("import sys, swarm, swarm.run, swarm.batch;"
            "print(any(m.split('.')[0] in ('gymnasium', 'pettingzoo') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize("mode", ["velocity", "heading", "command"])
def test_the_parallel_env_passes_pettingzoos_api_test(mode):
    parallel_api_test(ForagingParallelEnv(SMALL, max_steps=150, action_mode=mode),
                      num_cycles=200)


@pytest.mark.parametrize("mode", ["velocity", "heading", "command"])
def test_the_single_agent_env_passes_gymnasiums_env_checker(mode):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # advice on normalised and constant Box bounds
        check_env(ForagingEnv(SMALL, max_steps=100, action_mode=mode,
                              render_mode="rgb_array"), skip_render_check=False)


def _rollout(env, seed, n_steps, actions_seed=0):
    """Observations and rewards of n_steps random actions drawn from their own generator."""
    gen = np.random.default_rng(actions_seed)
    obs, _ = env.reset(seed=seed)
    low, high = env.action_space(env.agents[0]).low, env.action_space(env.agents[0]).high
    trail = [np.stack([obs[a] for a in env.agents])]
    rewards = []
    for _ in range(n_steps):
        acts = {a: gen.uniform(low, high) for a in env.agents}
        obs, rew, term, trunc, _ = env.step(acts)
        trail.append(np.stack([obs[a] for a in obs]))
        rewards.append([rew[a] for a in rew])
        if not env.agents:
            break
    return np.stack(trail), np.array(rewards)


def test_the_same_seed_and_actions_give_the_same_observations_and_others_differ():
    env = ForagingParallelEnv(SMALL, max_steps=500, reward="towards_largest")
    a, ra = _rollout(env, 9, 300)
    b, rb = _rollout(env, 9, 300)
    assert a.shape == (301, 3, env.observation_space("robot_0").shape[0])
    assert np.array_equal(a, b) and np.array_equal(ra, rb)
    c, _ = _rollout(env, 10, 300)                # another seed: other start poses
    assert not np.array_equal(a[0], c[0])
    d, _ = _rollout(env, 9, 300, actions_seed=1)  # other actions: other trajectory
    assert np.array_equal(a[0], d[0]) and not np.array_equal(a[-1], d[-1])


def test_reset_without_a_seed_follows_the_last_seed_given():
    env = ForagingParallelEnv(SMALL)
    env.reset(seed=4)
    first = env.reset()[0]["robot_0"]
    env.reset(seed=4)
    again = env.reset()[0]["robot_0"]
    assert np.array_equal(first, again)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)


def _random_walk_everywhere(env, seed, n_steps):
    """Drive every robot of a parallel env with the compiled random_walk."""
    ctrl = as_batch(random_walk.CONTROLLER)
    params = random_walk.CONTROLLER.make_params()
    p = params_to_array(params)
    obs, _ = env.reset(seed=seed)
    n = len(env.agents)
    memory = random_walk.init_memory(params, n)
    out = np.empty((n, CMD_SIZE))
    for step in range(n_steps):
        rows = np.ascontiguousarray(np.stack([obs[a] for a in env.agents]))
        out[:] = np.nan
        out[:, -1] = 0.0
        ctrl.decide_batch(rows, memory, p, seed, step, out)
        obs, *_ = env.step({a: out[i, :4] for i, a in enumerate(env.agents)})


@pytest.mark.parametrize("scenario", [SMALL, swarm.apply_overrides(
    swarm.constant_density_scenario(40), ["gripper.mode=beckers"])])
def test_random_walk_driving_every_agent_retraces_swarm_run(scenario):
    n_steps = 1200
    s = swarm.apply_overrides(scenario, [f"time.limit_s={n_steps * 0.1}",
                                         "time.record_every_s=10"])
    run = swarm.run(s, "random_walk", seed=6)
    assert run.n_steps == n_steps
    env = ForagingParallelEnv(s, action_mode="command", max_steps=n_steps)
    _random_walk_everywhere(env, 6, n_steps)
    w = env.sim.world
    assert env.sim.step_count == n_steps
    assert np.array_equal(w.robots.xy, run.records.robot_xy[-1])
    assert np.array_equal(w.robots.theta, run.records.robot_theta[-1])
    assert np.array_equal(w.pucks.xy, run.records.puck_xy[-1])
    assert np.array_equal(w.robots.path_length, run.path_length)
    assert run.path_length.min() > 1.0   # the robots really went somewhere


def test_the_single_agent_env_with_random_walk_for_all_retraces_swarm_run():
    n_steps = 800
    s = swarm.apply_overrides(SMALL, [f"time.limit_s={n_steps * 0.1}"])
    run = swarm.run(s, "random_walk", seed=2)
    env = ForagingEnv(s, others="random_walk", robot=1, action_mode="command",
                      max_steps=n_steps)
    obs, _ = env.reset(seed=2)
    # the learner runs random_walk too, with its own memory row
    params = random_walk.CONTROLLER.make_params()
    p = params_to_array(params)
    memory = random_walk.init_memory(params, 3)
    out = np.empty(CMD_SIZE)
    for step in range(n_steps):
        out[:] = np.nan
        out[-1] = 0.0
        random_walk.decide(obs, memory[1], p, 2, 1, step, out)
        obs, *_ = env.step(out[:4])
    assert np.array_equal(env.sim.world.robots.xy, run.records.robot_xy[-1])


def test_terminated_when_the_pucks_form_one_cluster_with_a_reward_for_each_merge():
    env = ForagingParallelEnv(TINY, reward="clusters_merged", max_steps=40_000,
                              action_mode="command")
    ctrl = as_batch(random_walk.CONTROLLER)
    params = random_walk.CONTROLLER.make_params()
    p = params_to_array(params)
    obs, info = env.reset(seed=1)
    clusters0 = info["robot_0"]["n_clusters"]
    memory = random_walk.init_memory(params, 2)
    out = np.empty((2, CMD_SIZE))
    total, step, term = 0.0, 0, {}
    while env.agents:
        rows = np.ascontiguousarray(np.stack([obs[a] for a in env.agents]))
        out[:] = np.nan
        out[:, -1] = 0.0
        ctrl.decide_batch(rows, memory, p, 1, step, out)
        obs, rew, term, trunc, infos = env.step({a: out[i, :4] for i, a in enumerate(env.agents)})
        assert rew["robot_0"] == rew["robot_1"]   # shared
        total += rew["robot_0"]
        step += 1
    assert term == {"robot_0": True, "robot_1": True}
    assert infos["robot_0"]["n_clusters"] == 1 and infos["robot_0"]["pucks_held"] == 0
    assert total == clusters0 - 1   # the merges sum to the clusters gone
    assert step < 40_000
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


def test_truncated_at_max_steps():
    env = ForagingParallelEnv(SMALL, max_steps=5)
    env.reset(seed=1)
    ends = []
    for _ in range(5):
        _, _, term, trunc, _ = env.step({a: np.zeros(3) for a in env.agents})
        ends.append((any(term.values()), all(trunc.values())))
    assert ends == [(False, False)] * 4 + [(False, True)] and env.agents == []


def test_largest_cluster_reward_is_the_change_of_the_largest_cluster():
    env = ForagingParallelEnv(TINY, reward="largest_cluster", max_steps=3000,
                              action_mode="heading")
    obs, info = env.reset(seed=3)
    gen = np.random.default_rng(0)
    largest = info["robot_0"]["largest_cluster"]
    for _ in range(3000):
        acts = {a: np.array([gen.uniform(-3, 3), 0.1, 1.0 + gen.integers(2)]) for a in env.agents}
        _, rew, _, _, infos = env.step(acts)
        now = infos["robot_0"]["largest_cluster"]
        assert rew["robot_0"] == now - largest
        largest = now
        if not env.agents:
            break


def test_towards_largest_pays_the_holder_for_carrying_a_puck_nearer():
    env = ForagingParallelEnv(SMALL, reward="towards_largest", shared_reward=False,
                              max_steps=2000, action_mode="command")
    obs, _ = env.reset(seed=5)
    sim = env.sim
    ctrl = as_batch(random_walk.CONTROLLER)
    params = random_walk.CONTROLLER.make_params()
    p = params_to_array(params)
    memory = random_walk.init_memory(params, 3)
    out = np.empty((3, CMD_SIZE))
    paid = 0
    for step in range(2000):
        held_before = sim.world.robots.holding.copy()
        target = sim.largest_xy.copy()
        members = sim.world.labels[:sim.n_pucks] == int(np.argmax(sim.world.sizes[:sim.n_clusters]))
        held = sim.world.robots.held[:, 0].copy()
        xy_before = sim.world.pucks.xy.copy()
        rows = np.ascontiguousarray(np.stack([obs[a] for a in env.agents]))
        out[:] = np.nan
        out[:, -1] = 0.0
        ctrl.decide_batch(rows, memory, p, 5, step, out)
        obs, rew, *_ = env.step({a: out[i, :4] for i, a in enumerate(env.agents)})
        for r in range(3):
            k = held[r]
            still = k >= 0 and sim.world.robots.held[r, 0] == k
            if still and not members[k]:
                now = sim.world.pucks.xy[k]
                want = np.hypot(*(xy_before[k] - target)) - np.hypot(*(now - target))
                assert rew[f"robot_{r}"] == pytest.approx(want, abs=1e-12)
                paid += 1
            elif held_before[r] == 0:
                assert rew[f"robot_{r}"] == 0.0
        if not env.agents:
            break
    assert paid > 50   # robots carried pucks for many steps


def test_render_gives_an_rgb_frame_that_changes_as_the_robots_move():
    env = ForagingParallelEnv(SMALL, render_mode="rgb_array")
    env.reset(seed=1)
    a = env.render()
    for _ in range(30):
        env.step({x: np.array([0.1, 0.0, 0.0]) for x in env.agents})
    b = env.render()
    env.close()
    assert a.shape == b.shape and a.shape[2] == 3 and a.dtype == np.uint8
    assert not np.array_equal(a, b)
    assert ForagingParallelEnv(SMALL).render() is None   # no render_mode: nothing drawn


def test_bad_options_and_actions_are_refused_by_name():
    with pytest.raises(ValueError, match="reward: 'nope'"):
        ForagingParallelEnv(SMALL, reward="nope")
    with pytest.raises(ValueError, match="action_mode"):
        ForagingParallelEnv(SMALL, action_mode="torque")
    with pytest.raises(ValueError, match="max_steps"):
        ForagingParallelEnv(SMALL, max_steps=0)
    with pytest.raises(ValueError, match="render_mode"):
        ForagingParallelEnv(SMALL, render_mode="human")
    with pytest.raises(ValueError, match=r"robot: 3 .*\[0, 2\]"):
        ForagingEnv(SMALL, robot=3)
    env = ForagingParallelEnv(SMALL)
    env.reset(seed=1)
    with pytest.raises(ValueError, match="no action for robot_2"):
        env.step({"robot_0": np.zeros(3), "robot_1": np.zeros(3)})
    with pytest.raises(ValueError, match="robot 1 is not finite"):
        env.step({a: np.array([0.0, np.nan if a == "robot_1" else 0.0, 0.0])
                  for a in env.agents})
    with pytest.raises(ValueError, match="robot 2 is not finite"):   # not clipped to the box
        env.step({a: np.array([0.0, np.inf if a == "robot_2" else 0.0, 0.0])
                  for a in env.agents})
    with pytest.raises(ValueError, match=r"shape \(3, 2\), expected \(3, 3\)"):
        env.step({a: np.zeros(2) for a in env.agents})
    with pytest.raises(ValueError, match="3 numbers a robot in velocity mode"):
        env.step({a: np.zeros(2 + (a == "robot_0")) for a in env.agents})
    single = ForagingEnv(SMALL, robot=1)
    single.reset(seed=1)
    with pytest.raises(ValueError, match="robot 1 is not finite"):
        single.step(np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match=r"shape \(1,\), expected \(1, 3\)"):
        single.step(0.5)
    with pytest.raises(ValueError, match="3 numbers a robot in velocity mode"):
        single.step(["fast", 0.0, 1.0])


def test_gymnasium_make_builds_the_single_agent_env():
    env = gymnasium.make(ENV_ID, scenario=SMALL, max_steps=10)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)


def test_the_random_policy_example_runs_and_reports(capsys):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "rl_random_policy.py"
    spec = importlib.util.spec_from_file_location("rl_random_policy", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = module.main(["--steps", "200", "--robots", "3"])
    assert out["steps"] == 200 and out["clusters"] >= 1
    assert "env steps/s" in capsys.readouterr().out
