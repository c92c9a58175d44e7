"""What the project's studies share: verdict wording, summary tables, censoring notes.

A study module defines its question, constants and scenarios, builds a list
of ``swarm.replicates.RunTask``, and hands them to ``swarm.study.execute``
(re-exported here with ``ExecOptions``); then it
summarises and plots from the files of the study folder only, so that
``swarm plot DIR`` redraws the same figures and the summary's verdicts follow
from numbers that are in the folder.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import Any

from swarm import stats
from swarm.study import ExecOptions, code_line, execute, read_manifest

__all__ = ["ExecOptions", "code_line", "execute", "read_manifest"]

#: Verdict words of the claim lines.
SUPPORTED = "SUPPORTED"
NOT_SHOWN = "NOT SHOWN"          # the direction agrees, or not enough evidence either way
CONTRADICTED = "CONTRADICTED"    # the data show the opposite, significantly
ALPHA = 0.05                     # significance level after Holm correction [default]


def scenario_dict(scen: Any) -> dict:
    from swarm.scenario import scenario_to_dict

    return scenario_to_dict(scen)


def fmt_min(x: float) -> str:
    """Minutes for a table: '> limit' for a censored statistic."""
    if x is None or math.isnan(x):
        return "n/a"
    if math.isinf(x):
        return "> limit"
    return f"{x:.1f}"


def fmt_spread(iqr: float, q1: float, q3: float) -> str:
    """'IQR (Q1–Q3)' in minutes; 'n/a' for an IQR that a censored quartile leaves unknown."""
    if math.isinf(q1):
        return "n/a (every quartile censored)"
    if math.isinf(q3) or math.isinf(iqr):
        return f"n/a ({fmt_min(q1)}–> limit)"
    return f"{fmt_min(iqr)} ({fmt_min(q1)}–{fmt_min(q3)})"


def fmt_completed(mean: float, sd: float) -> str:
    """'mean ± sd' of the completed runs; 'n/a (none completed)' when no run completed."""
    if mean is None or math.isnan(mean):
        return "n/a (none completed)"
    return f"{fmt_min(mean)} ± {fmt_min(sd)}"


def fmt_speedup(base_median: float, median: float, limit_min: float) -> str:
    """Speed-up over the baseline as a ratio of medians; 'n/a' when the group's is censored."""
    if math.isinf(median):
        return "n/a (median censored)"
    if math.isinf(base_median) and math.isfinite(median) and median > 0:
        return f"> {limit_min / median:.2f}×"  # the baseline median is > the limit
    s = stats.speedup(base_median, median)
    return "n/a" if math.isnan(s) else f"{s:.2f}×"


def fmt_p(p: float) -> str:
    if p is None or math.isnan(p):
        return "n/a"
    return f"{p:.2e}" if p < 1e-3 else f"{p:.3f}"


def faster_verdict(pairs: Sequence[dict], alpha: float = ALPHA) -> tuple[str, str]:
    """Verdict on "each A is faster than each B" from pairwise tests.

    pairs: dicts with ``fast``, ``slow`` (names), ``effect`` (P(fast's time
    < slow's time), ties half) and ``p_holm``. SUPPORTED when every pair
    points the claimed way (effect > 0.5) with p_holm < alpha; CONTRADICTED
    when some pair points the other way with p_holm < alpha; otherwise NOT
    SHOWN. Returns (verdict, reason).
    """
    if not pairs:
        return NOT_SHOWN, "no comparisons available"
    against = [p for p in pairs if p["effect"] < 0.5 and p["p_holm"] < alpha]
    agree = [p for p in pairs if p["effect"] > 0.5 and p["p_holm"] < alpha]

    def names(ps: Sequence[dict]) -> str:
        return ", ".join(f"{p['fast']} vs {p['slow']} (P={p['effect']:.2f}, "
                         f"p_Holm={fmt_p(p['p_holm'])})" for p in ps)

    if against:
        return CONTRADICTED, f"significantly the other way: {names(against)}"
    if len(agree) == len(pairs):
        return SUPPORTED, f"all {len(pairs)} comparisons faster and significant at " \
                          f"alpha={alpha} after Holm: {names(agree)}"
    missing = [p for p in pairs if p not in agree]
    return NOT_SHOWN, (f"{len(agree)} of {len(pairs)} comparisons significant the claimed way; "
                       f"not shown: {names(missing)}")


def cli(study_module: Any, name: str, argv: Sequence[str] | None = None) -> int:
    """``python -m studies.NAME [options]``: the same as ``swarm study NAME [options]``."""
    from swarm import cli

    return cli.main(["study", name, *(sys.argv[1:] if argv is None else argv)])


# ---- summaries from the folder's tables -------------------------------------------

def group_times(results: dict, group: str) -> tuple[Any, Any, int]:
    """(times in min, censored flags, failed runs) of one group, from results.csv columns."""
    import numpy as np

    sel = results["group"] == group
    ok = sel & (results["status"] == "ok")
    t = np.asarray(results["foraging_time_min"][ok], dtype=float)
    c = np.asarray(results["censored"][ok], dtype=bool)
    return t, c, int(sel.sum() - ok.sum())


def describe_rows(results: dict, groups: Sequence[str], limit_min: float,
                  baseline: str | None = None) -> tuple[list[str], dict]:
    """Markdown rows of the per-group table and the ``Describe`` of every group."""
    desc = {}
    for g in groups:
        t, c, failed = group_times(results, g)
        desc[g] = (stats.describe(t, c, limit=limit_min), failed)
    head = ["| group | runs | failed | censored | mean ± sd (restricted) | "
            "mean ± sd (completed) | median | IQR (Q1–Q3) |"
            + (f" speed-up vs {baseline} |" if baseline else ""),
            "|---|---|---|---|---|---|---|---|" + ("---|" if baseline else "")]
    rows = []
    for g in groups:
        d, failed = desc[g]
        lower = " (lower bound)" if d.n_censored else ""
        row = (f"| {g} | {d.n} | {failed} | {d.n_censored} | {fmt_min(d.mean)} ± "
               f"{fmt_min(d.sd)}{lower} | {fmt_completed(d.mean_completed, d.sd_completed)} | "
               f"{fmt_min(d.median)} | {fmt_spread(d.iqr, d.q1, d.q3)} |")
        if baseline:
            base = desc[baseline][0].median if baseline in desc else math.nan
            row += f" {fmt_speedup(base, d.median, limit_min)} |"
        rows.append(row)
    return head + rows, desc


def pairwise_rows(results: dict, groups: Sequence[str]) -> tuple[list[str], dict]:
    """Markdown rows of all pairwise Mann-Whitney tests (Holm-corrected) and the tests by pair."""
    pairs = [(a, b) for i, a in enumerate(groups) for b in groups[i + 1:]]
    tests = {}
    for a, b in pairs:
        ta, ca, _ = group_times(results, a)
        tb, cb, _ = group_times(results, b)
        tests[(a, b)] = stats.mann_whitney(ta, tb, ca, cb)
    adj = stats.holm([tests[p].p for p in pairs])
    out = {}
    rows = ["| A | B | U | p | p (Holm) | P(A faster than B) |", "|---|---|---|---|---|---|"]
    for (a, b), pa in zip(pairs, adj, strict=True):
        t = tests[(a, b)]
        out[(a, b)] = {"u": t.u, "p": t.p, "p_holm": float(pa), "effect": t.effect}
        out[(b, a)] = {"u": math.nan, "p": t.p, "p_holm": float(pa), "effect": 1.0 - t.effect}
        rows.append(f"| {a} | {b} | {t.u:.1f} | {fmt_p(t.p)} | {fmt_p(float(pa))} | "
                    f"{t.effect:.2f} |")
    return rows, out


CENSORING_NOTE = (
    "Censored runs (time limit reached before one cluster) are not dropped. Medians and "
    "quartiles rank them above every completed run (with one common limit this is the "
    "Kaplan–Meier estimate); a statistic that falls among them shows as '> limit'. The "
    "restricted mean counts them at the limit and is then a lower bound. Mann–Whitney U "
    "ranks them tied with each other and above all completed runs. Failed runs (errors) are "
    "listed and excluded.")
