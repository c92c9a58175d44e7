"""Scaling plot from ``bench_scale.py`` JSON: cost per robot-step vs robots.

    python benchmarks/plot_scale.py benchmarks/bench_scale.json benchmarks/bench_scale.png

One line per controller (CPU ns per robot-step at the constant-density
points), the named reference points marked, the NumPy baseline where it was
measured, and the target (the report's cost-ratio target times random_walk's cost at
10 robots and 490 pucks). The puck counts of the points, the same for every controller,
are written once, under the lowest line.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def cost_ratio_target(report: dict) -> float:
    """The cost-ratio target the report was measured against (its ``targets`` rows)."""
    return next(t["target"] for t in report["targets"] if t["name"].startswith("cost per"))


def plot(report: dict, out: Path) -> Path:
    """Write the PNG and return its path."""
    target = cost_ratio_target(report)
    fig, ax = plt.subplots(figsize=(9.0, 4.5), dpi=120)
    lowest: dict[int, tuple[float, int]] = {}
    for name, rows in report["scale"].items():
        series = sorted((r for r in rows if r["label"].startswith("n=")), key=lambda r: r["robots"])
        line, = ax.plot([r["robots"] for r in series], [r["ns_per_robot_step_cpu"] for r in series],
                        "o-", label=f"{name} (constant density)")
        for r in series:
            y = r["ns_per_robot_step_cpu"]
            if r["robots"] not in lowest or y < lowest[r["robots"]][0]:
                lowest[r["robots"]] = (y, r["pucks"])
        small = [r for r in rows if r["label"] == "named_small"]
        if small:
            ax.plot([small[0]["robots"]], [small[0]["ns_per_robot_step_cpu"]], "s",
                    color=line.get_color(), mfc="none", ms=9,
                    label=f"{name}: 10 robots, {small[0]['pucks']} pucks")
            if name == "random_walk":
                ax.axhline(target * small[0]["ns_per_robot_step_cpu"], color="grey", ls=":",
                           lw=1, label=f"{target:g}x random_walk's (10, 490) cost (target)")
    for n, (y, pucks) in lowest.items():
        ax.annotate(f"{pucks:,} pucks", (n, y), textcoords="offset points", xytext=(0, -12),
                    ha="center", fontsize=7, color="dimgrey")
    base = report.get("numpy_baseline_scale") or []
    base = sorted((r for r in base if r["label"].startswith("n=")), key=lambda r: r["robots"])
    if base:
        ax.plot([r["robots"] for r in base], [r["ns_per_robot_step_cpu"] for r in base], "x--",
                color="black", label="NumPy baseline (random_walk)")
    nbl = report.get("numpy_baseline")
    if nbl:
        ax.plot([nbl["robots"]], [1e9 / nbl["numpy_robot_steps_per_s_cpu"]], "kx", ms=9)
    ax.set_xscale("log")
    ax.set_yscale("log")
    if lowest:   # room for the puck counts under the lowest curve, and beside the ends
        ax.set_xlim(min(lowest) / 2.2, max(lowest) * 1.8)
        ax.set_ylim(bottom=min(y for y, _ in lowest.values()) / 2)
    ax.set_xlabel("robots (arena side 1.5 m * sqrt(n / 2))")
    ax.set_ylabel("CPU ns per robot-step")
    m = report.get("machine", {})
    cpu = m.get("cpu_model", "") + (f" ({m['cpu_target']})" if "cpu_target" in m else "")
    ax.set_title(f"Engine cost per robot-step vs swarm size\n{cpu}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # off the curves
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("json", type=Path, nargs="?", default=Path("benchmarks/bench_scale.json"))
    ap.add_argument("png", type=Path, nargs="?", default=Path("benchmarks/bench_scale.png"))
    args = ap.parse_args(argv)
    out = plot(json.loads(args.json.read_text()), args.png)
    print(f"wrote {out}")
    return out


if __name__ == "__main__":
    main()
