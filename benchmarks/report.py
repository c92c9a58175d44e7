"""Write BENCHMARKS.md from the benchmark JSON files, so the numbers never drift.

    python benchmarks/report.py          # reads benchmarks/*.json, writes BENCHMARKS.md
"""

from __future__ import annotations

import json
from pathlib import Path

HERE = Path(__file__).parent


def _rate(ns: float) -> str:
    per_s = 1e9 / ns
    return f"{ns:,.0f} ({per_s / 1e6:.2f} M/s)" if per_s >= 1e6 else f"{ns:,.0f} ({per_s / 1e3:.1f} k/s)"


def stage_table(stages: dict) -> str:
    """Markdown table of the per-stage profile: CPU ns per robot-step by stage."""
    cols = ["grid", "sense", "decide", "track", "move", "grip", "record"]
    head = ("| controller | robots | pucks | " + " | ".join(cols)
            + " | sum | production loop |\n|---|---:|---:|" + "---:|" * (len(cols) + 2))
    rows = []
    for p in stages["points"]:
        ns = p["ns_per_robot_step"]
        rows.append(f"| {p['controller']} | {p['robots']:,} | {p['pucks']:,} | "
                    + " | ".join(f"{ns[c]:,.0f}" for c in cols)
                    + f" | {p['with_record_ns']:,.0f} | {p['production_cpu_ns']:,.0f} |")
    return head + "\n" + "\n".join(rows)


def render_new(engine: dict, stages: dict, ab: dict | None, ctrl: dict,
               cost: dict | None = None, ab_physics: dict | None = None,
               ab_threads: dict | None = None, ab_queries: dict | None = None) -> str:
    """The sections measured by the current benchmarks (engine peers, stages, threads)."""
    pe = engine.get("peers")
    m = engine["machine"]
    out = ["In the Engine table above, the `bench_engine` row and the full-run wall time are "
           "of the current engine (bench_engine's load average at its start: "
           f"{m.get('load_average', [float('nan')])[0]:.1f}), as are the sections below up to "
           "Scale; the table's other rows, and the Scale and Studies sections, come from "
           "`bench_scale.json` and `bench_study.json` as last run (the load average in the "
           "header is bench_scale's; bench_scale's canonical rate is over several seeds' "
           "full runs, so it differs from bench_engine's). Each JSON holds its own machine "
           "and load readings.", "",
           "## Where the time goes (`bench_stages.json`)", "",
           f"CPU ns per robot-step of each stage (median of {stages['points'][0]['repeats']} "
           f"runs per point; load average {stages['load_average_start'][0]:.1f} at the start, "
           f"{stages['load_average_end'][0]:.1f} at the end; method in "
           "`benchmarks/bench_stages.py`: a benchmark-only copy of the loop reads the "
           "time-stamp counter between stages). `decide` includes the command check; "
           "`record` (every 60 s: cluster labelling, copies) is spread over the interval's "
           "robot-steps. `production loop` is the unmodified loop on the same worlds.", "",
           stage_table(stages), ""]
    t = stages.get("threads")
    if t:
        k = t["threads"]
        out += [f"`engine.threads = {k}` ({t['controller']}, {t['robots']:,} robots, "
                f"{t['pucks']:,} pucks, wall time, median of {t['repeats']}): "
                f"{t['wall_ns_per_robot_step_1']:,.0f} ns per robot-step with one thread, "
                f"{t[f'wall_ns_per_robot_step_{k}']:,.0f} with {k}: **{t['speedup']:.2f}x** "
                f"(target 1.6x; load average {t['load_average'][0]:.1f} on "
                f"{m.get('cpus')} cores); final states identical: {t['same_final_state']}.",
                ""]
    if ab_threads:
        a = ab_threads
        out += [f"The same measure, the engine before and after a change alternating in fresh "
                f"processes (`bench_ab_threads.json`, {len(a['rounds']) // 2} rounds each; "
                f"{a['machine_state']}): **{a['speedup_median_after']:.2f}x** after, "
                f"{a['speedup_median_before']:.2f}x before (medians); final states "
                f"identical: {a['same_final_state']}. {a['what']}.", ""]
    if pe:
        npy, py = pe["numpy"], pe["python_loop"]
        out += ["## Peers, same scenario, seeds and steps, one run (`bench_engine.json`)", "",
                "| peer | its robot-steps/s | the engine's over the same steps | engine / peer "
                "| final states identical |", "|---|---:|---:|---:|---|",
                f"| plain NumPy step (`numpy_baseline.py`), {npy['steps']} steps | "
                f"{npy['peer_robot_steps_per_s_cpu']:,.0f} | "
                f"{npy['engine_robot_steps_per_s_cpu']:,.0f} | {npy['ratio_cpu']:,.0f}x | "
                f"{all(npy['final_states_identical'])} |",
                f"| the engine's loop as pure Python (`python_loop.py`, JIT off), "
                f"{py['steps']} steps | {py['peer_robot_steps_per_s_cpu']:,.0f} | "
                f"{py['engine_robot_steps_per_s_cpu']:,.0f} | {py['ratio_cpu']:,.0f}x | "
                f"{all(py['final_states_identical'])} |", "",
                "Over the first steps of a run (robots still apart, pucks still on their grid) "
                "and including the call into the loop once per record interval.", ""]
    if cost:
        out += ["## Cost per robot-step at scale, every built-in controller "
                "(`bench_cost_ratio.json`)", "",
                f"CPU ns per robot-step at (10 robots, 490 pucks) and (10,000 robots, 100,000 "
                f"pucks), median of rounds in which the two points ran one after the other, "
                f"the ratio the median of the rounds' ratios (load average "
                f"{cost['load_average_start'][0]:.1f} to {cost['load_average_end'][0]:.1f}); "
                f"target <= {cost['target']:g}x:", "",
                "| controller | (10, 490) | (10,000, 100,000) | ratio | met? | fastest repeats "
                "(small, large, ratio) |", "|---|---:|---:|---:|---|---|"]

        for name, r in cost["controllers"].items():
            fast = [min(r[k]["all_ns_per_robot_step_cpu"]) for k in ("small", "large")]
            out.append(f"| {name} | {r['small']['ns_per_robot_step_cpu']:,.0f} | "
                       f"{r['large']['ns_per_robot_step_cpu']:,.0f} | {r['ratio_cpu']:.2f}x | "
                       f"{'yes' if r['met'] else 'no'} | {fast[0]:,.0f}, {fast[1]:,.0f}, "
                       f"{fast[1] / fast[0]:.2f}x |")
        spread = max(max(ns) / min(ns) for ns in (r["large"]["all_ns_per_robot_step_cpu"]
                                                   for r in cost["controllers"].values()))
        out += ["", f"The repeats of the large point differ by up to {spread:.1f}x (every "
                "repeat is in the JSON); the fastest repeats show the engine with the least "
                "interference.", ""]
    for title, name, data in (("the speed work", "bench_ab.json", ab),
                              ("the gripper and steering revision (from commit acac092)",
                               "bench_ab_physics.json", ab_physics),
                              ("the puck queries' empty rows, the inlined overlap test and the "
                               "unrolled command rows, from the tree of the `bench_engine` run",
                               "bench_ab_queries.json", ab_queries)):
        if not data:
            continue
        rounds = next(iter(data["controllers"].values()))["rounds"]
        if "before_commit" in data:
            title += f" (commit {data['before_commit']} -> {data['after_commit']})"
        out += [f"## Before and after {title}, alternating in one run (`{name}`)",
                "", f"Full canonical runs (median of seeds, median of {len(rounds)} alternating "
                f"rounds; load average {data['load_average_start'][0]:.1f} to "
                f"{data['load_average_end'][0]:.1f}); the ratio of each round in brackets:", "",
                "| controller | before | after | speed-up (rounds) |", "|---|---:|---:|---:|"]
        for ctrl_name, r in data["controllers"].items():
            each = ", ".join(f"{x['after'] / x['before']:.2f}" for x in r["rounds"])
            out.append(f"| {ctrl_name} | {r['before_robot_steps_per_s_cpu']:,.0f} | "
                       f"{r['after_robot_steps_per_s_cpu']:,.0f} | {r['speedup']:.2f}x "
                       f"({each}) |")
        out.append("")
    return "\n".join(out)


def render(scale: dict, engine: dict, study: dict, ctrl: dict) -> str:
    m = scale["machine"]
    c, nb, mem, cr = scale["canonical"], scale["numpy_baseline"], scale["memory"], scale["cost_ratio"]
    mems = scale.get("memory_by_controller") or {"random_walk": mem}
    others = "; ".join(f"{k}: {v['peak_rss_mb']:.1f} MB, its own per-robot state included"
                       for k, v in mems.items() if k != mem.get("controller")) or "no other"
    names = list(scale["scale_summary"])
    cols = {name: {(a, b): ns for a, b, ns in scale["scale_summary"][name]} for name in names}
    points = sorted(cols[names[0]], key=lambda p: (p[0], p[1]))
    table = "\n".join(f"| {n:,} | {p:,} | " + " | ".join(_rate(cols[k][(n, p)]) for k in names)
                      + " |" for n, p in points)
    comp = scale["compile"]
    runs = ", ".join(f"{x / 1e6:.2f}" for x in c["all_robot_steps_per_s_cpu"])
    sp, sm = study["speed"], study["memory"]
    adv_full = ctrl["advisor_vs_random_walk"]
    adv_fixed = ctrl["advisor_vs_random_walk_fixed_steps"]
    per_seed = [a / b for a, b in zip(ctrl["controllers"]["immune_amygdala_advisor"]["rates"],
                                      ctrl["controllers"]["random_walk"]["rates"], strict=True)]
    return f"""# Benchmarks

Generated by `python benchmarks/report.py` from `benchmarks/bench_scale.json`,
`bench_engine.json`, `bench_stages.json`, `bench_ab.json`, `bench_study.json` and
`bench_controllers.json`. Machine: this 2-core shared VM ({m['cpu_model']}, compiled for
{m.get('cpu_target', 'an unrecorded CPU')},
Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}); load average
{scale['load_average_start'][0]:.2f} when the scale suite started. Times are CPU time of the
measuring thread (`time.thread_time`) unless said otherwise; every point is a median of
repeats, and every ratio uses numbers from one run. Single runs on this VM vary by up to
~40 % (the three canonical runs of the scale suite: {runs} M robot-steps/s).

## Commands

```sh
python benchmarks/bench_engine.py --out benchmarks/bench_engine.json
python benchmarks/bench_stages.py --out benchmarks/bench_stages.json
git archive <old commit> | (mkdir -p /tmp/before && tar -x -C /tmp/before)
python benchmarks/bench_ab.py --before /tmp/before --out benchmarks/bench_ab.json
# the same with <old commit> = acac092 (before the gripper and steering revision):
#   --out benchmarks/bench_ab_physics.json
# and with <old commit> = 784d30b (the tree bench_engine.json was measured on), --rounds 9:
#   --out benchmarks/bench_ab_queries.json
python benchmarks/run_digests.py --check benchmarks/results/run_digests.json   # identity
python benchmarks/bench_scale.py --max-s 10 --out benchmarks/bench_scale.json
python benchmarks/plot_scale.py benchmarks/bench_scale.json benchmarks/bench_scale.png
python benchmarks/bench_study.py --out benchmarks/bench_study.json
python benchmarks/bench_controllers.py --repeats 9 --out benchmarks/bench_controllers.json
python benchmarks/bench_khepera.py; python benchmarks/bench_quadruped.py
python benchmarks/report.py                                               # this file
python benchmarks/bench_scale.py --quick --out /tmp/scale.json            # smoke, ~10 s
```

## Engine (canonical scenario: 2 robots, 49 pucks, random_walk, full 8-hour runs)

| measure | value | target |
|---|---|---|
| robot-steps/s, `bench_engine` (median of {engine['canonical']['repeats']}) | {engine['canonical']['robot_steps_per_s_cpu']:,.0f} | >= 5,000,000 |
| robot-steps/s, `bench_scale` (median of {len(c['all_robot_steps_per_s_cpu'])}) | {c['robot_steps_per_s_cpu']:,.0f} | >= 5,000,000 |
| one full canonical run, wall | {engine['canonical_full_run_wall_s']:.2f} s | |
| new process to simulating, warm numba cache | {comp['random_walk']['cached_start_s']:.2f} s | <= 3 s |
| new process, empty cache (compiles everything) | {comp['random_walk']['cold_compile_s']:.1f} s | |
| plain NumPy step (`numpy_baseline.py`), same scenario and run | {nb['numpy_robot_steps_per_s_cpu']:,.0f} robot-steps/s: the engine is **{nb['ratio_cpu']:.0f}x** faster; final states identical: {all(nb['final_states_identical'])} | >= 20x |

## Scale (constant robot density; plot `benchmarks/bench_scale.png`)

Arena side 1.5 m * sqrt(n / 2), pucks on a grid (~49 n / 2, capped at 100,000 = 250 x 400);
the named small point is 10 robots and 490 pucks. World construction is timed apart and left
out. CPU ns per robot-step (robot-steps/s):

| robots | pucks | {' | '.join(names)} |
|---:|---:|{'---:|' * len(names)}
{table}

| target | measured | met? |
|---|---|---|
| cost per robot-step at (10,000, 100,000) <= 2x the cost at (10, 490) | {', '.join(f"{k} {v['ratio_cpu']:.1f}x" for k, v in cr.items())} | {'; '.join(f"{k}: **{'yes' if v['ratio_cpu'] <= 2 else 'no'}**" for k, v in cr.items())} |
| canonical >= 5,000,000 robot-steps/s on one core | {c['robot_steps_per_s_cpu']:,.0f} | {'yes' if c['robot_steps_per_s_cpu'] >= 5e6 else 'no'} |
| >= 20x the NumPy baseline, same scenario, same run | {nb['ratio_cpu']:.0f}x | {'yes' if nb['ratio_cpu'] >= 20 else 'no'} |
| peak memory, 10,000 robots and 100,000 pucks, < 200 MB | {mem['controller']} (the engine's own footprint) {mem['peak_rss_mb']:.1f} MB, whole process ({mem['rss_after_imports_mb']:.1f} MB of it is the interpreter with numpy, numba and the loaded engine); with {others} | {'yes' if mem['peak_rss_mb'] < 200 else 'no'} (engine) |

Where the cost goes at scale: every neighbour query (robot contacts, IR, scoop, puck ahead,
cluster ahead, cluster labelling) goes through cell lists and costs O(1) work per robot, so the
step of a controller that reads only local senses (random_walk, which declares no concentration
sensing: `Controller.senses`, docs/engine.md) does the same work per robot from 10 to 10,000
robots; its time per robot-step grows somewhat at the largest sizes by memory traffic (each
robot's cells and pucks come from memory rather than cache: the stage table above, grip and
sense at 10,000 robots). A put-down into a full puck-grid cell no longer makes the rest of
its step scan every puck (the cell's extra pucks are listed instead; docs/engine.md): at
10,000 robots that one step had been most of random_walk's cost. Each scale point is timed after {scale['config'].get('warmup_steps', 0)} untimed steps
(the first touches of a freshly built world are a construction cost).

The whole-arena concentration detectors cannot be O(1): each robot needs exact counts of all
pucks in five sectors. Below 7,000 pucks they are counted by brute force (branch-free SIMD,
~1.1 ns per puck and robot), above it by the grid method (row by row: puck-by-puck tests only
in the cells a sector edge crosses, read from cell-ordered positions, and prefix counts for the
runs of cells between them): O(sqrt(pucks)) per robot for the five sectors together (sub-linear), about 27 us per robot at 100,000 pucks (brute force: 110 us). What keeps
the heaviest controller's cost per robot-step bounded nonetheless is that it reads the detectors only when it
chooses a new goal sector (every 3 s, and after a drop) and says so in its command
(`out[CMD_SENSE]`, docs/engine.md): the engine computes them for a robot about once in 30
steps, with bit-identical results (tested).

The last series is the heaviest controller with the optional finite detector range
(`sensors.concentration_range` = 1.5 m, the canonical arena's side; exact counts of the pucks
within it, from the puck grid around the robot): its cost per robot follows the number of
pucks in range, not the arena. That is a different sensor from the chapter's whole-arena
detector, offered for large arenas; the studies use the whole arena.

Threads (`engine.threads`, default 1): sense, decide and track run over robots in parallel,
and so do the moves of the robots no other robot can touch in the step; the other moves and
the grip run in index order, with results bit-identical to one thread (docs/engine.md).

## Studies and other packages

- Replicate runner, {sp['runs']} canonical runs: serial {sp['serial_s']:.1f} s, 2 worker
  processes {sp['process_2_workers_s']:.1f} s: **{sp['speedup']:.2f}x** (target 1.7x), results
  identical: {sp['results_identical']}. With only 16 runs the pool start-up (~1 s per worker to
  import and load the cache) held it at 1.39x.
- A {sm['runs']:,}-run study's main process: peak {sm['rss_mb_peak']:.0f} MB, growth
  {sm['growth_mb_10pct_to_end']:+.2f} MB from 10 % of the runs to the end (results stream to disk).
- Controllers (`bench_controllers.json`, median of {ctrl['repeats']} seeds, the controllers
  taking turns): immune_amygdala_advisor runs at **{adv_full:.2f}x** random_walk's
  robot-steps/s over full canonical runs (up to {ctrl['time_limit_s'] / 3600:.0f} h) and
  {adv_fixed:.2f}x over a fixed number of steps (target >= 0.7x); seed by seed over full
  runs {min(per_seed):.2f}x to {max(per_seed):.2f}x, by how each run unfolds (and the
  machine's noise).
- Khepera (`docs/results/khepera/bench_khepera.json`): ~830,000 episode steps/s unloaded.
- Quadruped (`benchmarks/results/quadruped.json`): episodes run 114-168x real time on one core.
"""


def render_python(bench: dict) -> str:
    """The section of ``bench_python.json``: the batch path beside the other two."""
    m = bench["machine"]
    paths = (("compiled", "compiled random_walk"), ("batch_numpy", "NumPy batch random_walk_numpy"),
             ("per_robot_python", "per-robot Python random_walk"),
             ("batch_floor", "batch floor (4 column writes)"),
             ("batch_compiled_rows", "batch path, compiled decide over the rows"))
    paths = tuple(pk for pk in paths if pk[0] in bench["points"][0])   # older files lack one
    rows = "\n".join(
        f"| {p['robots']:,} | {p['pucks']:,} | "
        + " | ".join(f"{p[k]['median_robot_steps_per_cpu_s']:,.0f}" for k, _ in paths)
        + f" | {p['batch_over_per_robot']:.1f}x | {p['batch_over_compiled']:.2f}x | "
        f"{all(p['batch_equals_compiled']) and all(p.get('compiled_rows_equal_compiled', []))} |"
        for p in bench["points"])
    by_n = {p["robots"]: p for p in bench["points"]}
    t, met = bench["targets"], bench["met"]

    def step_us(p: dict, k: str) -> float:   # CPU microseconds per step of the world
        return p["robots"] / p[k]["median_robot_steps_per_cpu_s"] * 1e6

    def us(p: dict, k: str) -> str:   # one decimal below 10 us
        v = step_us(p, k)
        return f"{v:.1f}" if v < 10 else f"{v:,.0f}"

    costs = "; ".join(
        f"{p['robots']:,} robots: " + ", ".join(
            f"{label} {us(p, k)}" for k, label in (
                ("compiled", "compiled"), ("batch_compiled_rows", "batch path with the compiled "
                 "decide"), ("batch_floor", "batch floor"), ("batch_numpy", "NumPy batch"))
            if k in p)
        for p in bench["points"])
    p100 = by_n[100]
    if "batch_compiled_rows" in p100:
        own = step_us(p100, "batch_compiled_rows") - step_us(p100, "compiled")
        decide = step_us(p100, "batch_numpy") - step_us(p100, "batch_compiled_rows")
        allowed = step_us(p100, "per_robot_python") / t["batch_over_per_robot_at_100"]
        budget = allowed - step_us(p100, "batch_compiled_rows")
        split = (
            f"At 100 robots the batch path's own cost, the excess of the compiled decide run "
            f"through it over the compiled loop (the same dynamics), is {own:.1f} us a step (its "
            f"entry-point calls, `swarm/batch.py`; through numba's dispatcher each would "
            f"cost tens of microseconds more, for resolving the types of the world's structs), "
            f"and the NumPy batch's excess over that, its `decide_batch`, {decide:.1f} us: several "
            f"dozen NumPy calls a step for random_walk's rules (more in steps where robots put "
            f"down, turn or wander), each costing about the same whatever the number of robots. "
            f"{t['batch_over_per_robot_at_100']:.0f}x the per-robot path would be a step of "
            f"{allowed:.1f} us, which leaves {budget:.1f} us for `decide_batch` beside the rest "
            f"of the path: {budget / decide:.0%} of what it costs. The floor's robots drive other "
            f"paths than random_walk's (straight on), so its column differs by dynamics too.")
    else:   # a file from before the compiled-rows path: the floor is the only reference
        split = (
            "The batch path's own cost is the\nfloor's excess over the compiled loop at 2 robots "
            "(two entry-point calls a step,\n`swarm/batch.py`; through numba's dispatcher each "
            "would cost tens of microseconds more, for\nresolving the types of the world's "
            "structs); the floor's robots drive other paths than\nrandom_walk's, so at more "
            "robots the columns differ by dynamics too. The rest of the NumPy\nbatch's cost is "
            "`decide_batch`: several dozen NumPy calls a step for random_walk's rules\n(more in "
            "steps where robots put down, turn or wander), each costing about the same whatever"
            "\nthe number of robots.")
    references = ("three ways, and the batch path's floor and its cost with the compiled "
                  "decide, in one\nprocess," if "batch_compiled_rows" in p100 else
                  "three ways in one process,")
    yes = {True: "yes", False: "**no**"}

    def spread(p: dict) -> str:   # the range of the repeats' own ratios (paths took turns)
        r = [b / q for b, q in zip(p["batch_numpy"]["rates"], p["per_robot_python"]["rates"],
                                   strict=True)]
        return f" (repeats {min(r):.1f}-{max(r):.1f}x)"

    envs = bench.get("environments", {"skipped": "not measured in this run"})
    if "skipped" in envs:
        env_text = f"RL environments: {envs['skipped']}."
    else:
        env_text = (
            f"RL environments on the canonical scenario ({envs['robots']} robots, a fixed "
            f"action, median of {bench['repeats']}): `ForagingEnv` (one learning robot, "
            f"random_walk driving the other in one compiled call a step) "
            f"{envs['ForagingEnv']['env_steps_per_cpu_s']:,.0f} env steps per CPU second; "
            f"`ForagingParallelEnv` (every robot an agent) "
            f"{envs['ForagingParallelEnv']['env_steps_per_cpu_s']:,.0f}.")
    return f"""
## Python controllers (`bench_python.json`)

`python benchmarks/bench_python.py --out benchmarks/bench_python.json`: random_walk's rules
{references} on the same worlds, seeds and steps (canonical for 2 robots,
constant density for 100 and 1,000), robot-steps per CPU second (median of
{bench['repeats']} repeats in which the paths take turns; load
average {m['load_average_start'][0]:.2f} at the start, {m['load_average_end'][0]:.2f} at the
end: on this shared VM compare the columns, measured side by side, more than the absolute
numbers).

| robots | pucks | {' | '.join(label for _, label in paths)} | batch / per-robot | batch / compiled | batch state == compiled |
|---:|---:|{'---:|' * len(paths)}---:|---:|---|
{rows}

| target | measured | met? |
|---|---|---|
| NumPy batch >= {t['batch_numpy_at_100']:,.0f} robot-steps/s at 100 robots | {by_n[100]['batch_numpy']['median_robot_steps_per_cpu_s']:,.0f} | {yes[met['batch_numpy_at_100']]} |
| NumPy batch >= {t['batch_numpy_at_1000']:,.0f} robot-steps/s at 1,000 robots | {by_n[1000]['batch_numpy']['median_robot_steps_per_cpu_s']:,.0f} | {yes[met['batch_numpy_at_1000']]} |
| NumPy batch >= {t['batch_over_per_robot_at_100']:.0f}x the per-robot Python path at 100 robots | {by_n[100]['batch_over_per_robot']:.1f}x{spread(by_n[100])} | {yes[met['batch_over_per_robot_at_100']]} |

Where the time goes, CPU microseconds per step: {costs}. {split} So the batch path gains on the per-robot one as robots are added, and
its cost per robot-step falls towards the compiled one's.

{env_text}
"""


def main() -> None:
    load = lambda name: json.loads((HERE / name).read_text())  # noqa: E731
    text = render(load("bench_scale.json"), load("bench_engine.json"), load("bench_study.json"),
                  load("bench_controllers.json"))
    opt = lambda name: load(name) if (HERE / name).exists() else None  # noqa: E731
    new = render_new(load("bench_engine.json"), load("bench_stages.json"), opt("bench_ab.json"),
                     load("bench_controllers.json"), opt("bench_cost_ratio.json"),
                     opt("bench_ab_physics.json"), opt("bench_ab_threads.json"),
                     opt("bench_ab_queries.json"))
    at = text.index("## Scale")
    text = text[:at] + new + "\n" + text[at:]
    if (HERE / "bench_python.json").exists():
        text += render_python(load("bench_python.json"))
    (HERE.parent / "BENCHMARKS.md").write_text(text)


if __name__ == "__main__":
    main()
