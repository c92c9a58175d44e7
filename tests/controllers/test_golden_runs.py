"""Golden runs: every built-in controller, on a busy Tsankova world and on Beckers' world,
gives the trajectories, puck positions and event counts committed in ``golden_runs.json``.

The committed results under docs/results/ are regenerated bit for bit by their
commands; this is the cheap guard of that promise. Any change to a controller's
decisions or its random draws (say, another draw index for a tie-break, which keeps the
behaviour's distribution and so passes every statistical test) changes these numbers.
Positions are compared to 1e-9 m, not bit for bit, so a last-bit difference of a
platform's libm does not count; events exactly.

A deliberate change of the model changes them too: regenerate with
``python -m tests.controllers.test_golden_runs --write`` and say so in the commit.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import swarm

GOLDEN = Path(__file__).with_name("golden_runs.json")
CONTROLLERS = ("random_walk", "concentration", "immune", "immune_amygdala",
               "immune_amygdala_advisor")
WORLDS = {
    # 8 robots among 36 pucks in a 1 m arena: contacts, pick-ups and drops within a minute
    "tsankova": (swarm.canonical_scenario(), [
        "arena.width=1.0", "arena.height=1.0", "robots.count=8", "pucks.grid_rows=6",
        "pucks.grid_cols=6", "time.limit_s=60", "time.record_every_s=20"]),
    # Beckers' scoop and release, 6 robots
    "beckers1994": (swarm.load_scenario("beckers1994"), [
        "robots.count=6", "time.limit_s=120", "time.record_every_s=40"]),
}
SEED = 11


def golden_run(world: str, controller: str) -> dict:
    base, overrides = WORLDS[world]
    res = swarm.run(swarm.apply_overrides(base, overrides), controller, seed=SEED)
    rec = res.records
    return {"events": {k: int(v) for k, v in sorted(res.events.items())},
            "n_clusters": rec.n_clusters.tolist(),
            "robot_xy": rec.robot_xy[-1].tolist(),
            "puck_xy": rec.puck_xy[-1].tolist(),
            "path_length": res.path_length.tolist()}


def _load() -> dict:
    return json.loads(GOLDEN.read_text())


@pytest.mark.parametrize("world", sorted(WORLDS))
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_a_built_in_controller_gives_its_golden_run(world, controller):
    want = _load()[world][controller]
    got = golden_run(world, controller)
    assert want["events"]["pickups"] > 0, "a golden run that picks nothing up guards little"
    assert got["events"] == want["events"]
    assert got["n_clusters"] == want["n_clusters"]
    for key in ("robot_xy", "puck_xy", "path_length"):
        np.testing.assert_allclose(got[key], want[key], rtol=0, atol=1e-9, err_msg=key)


def main(argv: list[str]) -> None:
    if argv != ["--write"]:
        sys.exit("usage: python -m tests.controllers.test_golden_runs --write")
    out = {w: {c: golden_run(w, c) for c in CONTROLLERS} for w in sorted(WORLDS)}
    GOLDEN.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {GOLDEN}")


if __name__ == "__main__":
    main(sys.argv[1:])
