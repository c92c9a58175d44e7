"""Digests of whole runs, to show that an engine change leaves every result bit-identical.

    python benchmarks/run_digests.py --out /tmp/before.json           # before a change
    python benchmarks/run_digests.py --check /tmp/before.json         # after: exit 1 on a diff

For every built-in controller, a few seeds and three scenarios (the canonical task, a crowded
arena with 12 robots, and the Beckers 1994 scenario), one sha256 over everything a run
returns that the world computed: the record arrays (poses, puck positions, levels, holders,
cluster labels, counts), the event counters (not the puck grid's growths, a property of
the grid), path lengths, minimum clearances and the number of steps. The committed
``benchmarks/results/run_digests.json`` holds the digests of the model as it stands
(computed by this script; last regenerated when put-downs moved to the decision pose
and Beckers' release to the moment the extra puck comes in, which changed every
Tsankova and Beckers run on purpose; the engine work before that left them alone).
Short time limits keep the whole set to about a minute.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import swarm  # noqa: E402
from swarm.record import ARRAY_FIELDS  # noqa: E402

CONTROLLERS = ("random_walk", "concentration", "immune", "immune_amygdala",
               "immune_amygdala_advisor")
SEEDS = (1, 2, 3)


def scenarios() -> dict[str, swarm.Scenario]:
    """The scenarios digested: canonical, crowded (12 robots in the canonical arena), Beckers."""
    canon = swarm.apply_overrides(swarm.canonical_scenario(),
                                  ["time.limit_s=3600", "time.record_every_s=30"])
    crowded = swarm.apply_overrides(canon, ["robots.count=12", "time.limit_s=1200"])
    beckers = swarm.load_scenario("beckers1994", ["time.limit_s=1200",
                                                  "time.record_every_s=30"])
    return {"canonical": canon, "crowded": crowded, "beckers1994": beckers}


def run_digest(res: swarm.RunResult) -> str:
    """sha256 of the run's records, events, path lengths, clearances and step count."""
    h = hashlib.sha256()
    for f in ARRAY_FIELDS:
        h.update(np.ascontiguousarray(getattr(res.records, f)).tobytes())
    # the grid's growths are a fact of the grid (derived data), not of the world
    events = {k: v for k, v in res.events.items() if k != "puck_grid_growths"}
    h.update(json.dumps(events, sort_keys=True).encode())
    h.update(np.ascontiguousarray(res.path_length).tobytes())
    h.update(np.ascontiguousarray(res.min_clearance).tobytes())
    h.update(str(res.n_steps).encode())
    return h.hexdigest()


def all_digests(overrides: list[str] | None = None,
                only: list[str] | None = None) -> dict[str, str]:
    out = {}
    for sname, scen in scenarios().items():
        if only and sname not in only:
            continue
        if overrides:
            scen = swarm.apply_overrides(scen, overrides)
        for ctrl in CONTROLLERS:
            for seed in SEEDS:
                out[f"{sname}/{ctrl}/{seed}"] = run_digest(swarm.run(scen, ctrl, seed=seed))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, help="write the digests to this JSON file")
    ap.add_argument("--check", type=Path, help="compare with the digests in this JSON file")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="scenario override for every run (e.g. engine.threads=2)")
    ap.add_argument("--scenarios", default=None,
                    help="comma-separated subset of canonical,crowded,beckers1994")
    args = ap.parse_args(argv)
    only = args.scenarios.split(",") if args.scenarios else None
    digests = all_digests(args.set, only)
    if args.out:
        args.out.write_text(json.dumps(digests, indent=1, sort_keys=True) + "\n")
    if args.check:
        ref = json.loads(args.check.read_text())
        if only:
            ref = {k: v for k, v in ref.items() if k.split("/")[0] in only}
        bad = sorted(k for k in ref if digests.get(k) != ref[k])
        missing = sorted(set(ref) ^ set(digests))
        print(f"{len(ref) - len(bad)} of {len(ref)} runs identical" +
              (f"; differ: {', '.join(bad)}" if bad else "") +
              (f"; not in both: {', '.join(missing)}" if missing else ""))
        return 1 if bad or missing else 0
    print(f"{len(digests)} digests" + (f" written to {args.out}" if args.out else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
