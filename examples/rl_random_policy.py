"""Roll out a random policy in the foraging world as a PettingZoo parallel environment.

    python examples/rl_random_policy.py [--steps 3000] [--robots 6] [--seed 1]

Every robot is an agent; each step every agent samples an action from its action
space (velocity mode: linear and angular velocity, and a grip command). Prints the
environment steps per second and how many clusters the pucks ended in. Needs the
``rl`` extra (``pip install "swarm-foraging[rl]"``); see docs/envs.md.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import swarm
from swarm.envs import ForagingParallelEnv


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--robots", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    scenario = swarm.apply_overrides(swarm.canonical_scenario(), [f"robots.count={args.robots}"])
    env = ForagingParallelEnv(scenario, reward="clusters_merged", max_steps=args.steps)
    obs, infos = env.reset(seed=args.seed)
    start = infos["robot_0"]["n_clusters"]
    policy = np.random.default_rng(args.seed)   # the policy's own randomness
    space = env.action_space("robot_0")
    total = 0.0
    steps = 0
    t0 = time.perf_counter()
    while env.agents:
        actions = {a: policy.uniform(space.low, space.high) for a in env.agents}
        obs, rewards, terminations, truncations, infos = env.step(actions)
        total += rewards["robot_0"]
        steps += 1
    wall = time.perf_counter() - t0
    end = infos["robot_0"]
    print(f"{steps} steps of {args.robots} robots in {wall:.2f} s: {steps / wall:,.0f} env "
          f"steps/s ({steps * args.robots / wall:,.0f} robot-steps/s)")
    print(f"clusters: {start} at the start, {end['n_clusters']} at the end "
          f"(largest {end['largest_cluster']} pucks; shared reward {total:+.0f})")
    env.close()
    return {"steps": steps, "steps_per_s": steps / wall, "clusters": end["n_clusters"]}


if __name__ == "__main__":
    main()
