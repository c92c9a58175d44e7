"""Mutation testing: small deliberate bugs that the test suite must catch.

Each mutant is one textual change to one source file: a curated list (bugs the
suite once missed) plus mutants generated from the syntax tree of the core
modules (comparison operators, +-1 on integer constants, and/or, a dropped
``not`` or unary minus, min/max, +/-, * and /, True/False, augmented
assignments). A mutant is applied to a private copy of the repository (its git
files) and the tests mapped to the mutated module run against it with a fresh
numba cache and a fresh bytecode cache, so no old machine code can hide it. The
mutant is *killed* if those tests fail (or time out), *survived* if they pass.

Results are appended to a JSON-lines file as each mutant finishes; a rerun skips
the mutants already there (same id, same source file), so a run can be stopped
and resumed at will. ``--summary`` collates them into a JSON report. Not part of
CI (each mutant recompiles the engine: about a minute per mutant).

    python -m benchmarks.mutation --curated                      # the curated list
    python -m benchmarks.mutation --generated --sample 40 --seed 1
    python -m benchmarks.mutation --list --generated             # show, run nothing
    python -m benchmarks.mutation --summary                      # JSON + Markdown table

See docs/mutation.md for the last report.
"""

from __future__ import annotations

import argparse
import ast
import copy
import dataclasses
import fnmatch
import hashlib
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "benchmarks" / "results" / "mutation.jsonl"
SUMMARY = REPO / "benchmarks" / "results" / "mutation.json"
DEFAULT_TIMEOUT_S = 1800.0   # per mutant; a mutant that hangs the tests counts as killed
CORE = ("swarm/kernels/*.py", "swarm/step.py", "swarm/replicates.py", "swarm/controller.py",
        "controllers/*.py",
        "legged/ga.py", "legged/evolve.py", "legged/khepera/robot.py",
        "legged/quadruped/tasks.py")


@dataclasses.dataclass(frozen=True)
class Mutant:
    """One change: the text ``before`` at char ``offset`` of ``path`` becomes ``after``."""

    id: str
    path: str
    offset: int
    before: str
    after: str
    kind: str
    line: int
    note: str = ""

    def apply(self, source: str) -> str:
        """The mutated source; raises ValueError if ``source`` does not hold ``before``."""
        if source[self.offset:self.offset + len(self.before)] != self.before:
            raise ValueError(f"{self.id}: {self.before!r} not at offset {self.offset}")
        return source[:self.offset] + self.after + source[self.offset + len(self.before):]


# ---- curated mutants --------------------------------------------------------------------
# (id, file, exact text (must occur once), replacement, what the bug is)
CURATED: tuple[tuple[str, str, str, str, str], ...] = (
    ("cluster-strict", "swarm/kernels/clusters.py",
     "if dx * dx + dy * dy <= lim2:", "if dx * dx + dy * dy < lim2:",
     "cluster test `<= lim2` -> `< lim2`"),
    ("ga-elitism-plus-one", "legged/ga.py",
     "int(p.tournament_k), int(p.elitism),", "int(p.tournament_k), int(p.elitism) + 1,",
     "GA elitism `int(p.elitism)` -> `int(p.elitism) + 1`"),
    ("rng-stream-ignored", "swarm/kernels/rng.py",
     "z = _mix(z ^ (np.uint64(stream) + _GOLDEN))", "z = _mix(z ^ (np.uint64(0) + _GOLDEN))",
     "RNG stream id ignored in the hash"),
    ("check-mode-disabled", "swarm/controller.py",
     "if out[CMD_MODE] not in (MODE_HEADING, MODE_VELOCITY):", "if False:",
     "check_controller's mode check disabled"),
    ("khepera-outside-weight", "legged/khepera/robot.py",
     '"outside": {"outside": 3.0,', '"outside": {"outside": 1.0,',
     "Khepera outside weight 3.0 -> 1.0 (the stage-3 weight of objects put outside)"),
    ("quadruped-walk-abs", "legged/quadruped/tasks.py",
     "max(0.0, distance) * phase_score", "abs(distance) * phase_score",
     "quadruped walk score `max(0.0, distance)` -> `abs(distance)`"),
    ("resume-retries-failed", "swarm/replicates.py",
     'payload is None or (retry_failed and payload["status"] != "ok")',
     'payload is None or (payload["status"] != "ok")',
     "study resume retries failed runs (`retry_failed and` dropped)"),
    ("move-ignores-walls", "swarm/kernels/collide.py",
     "if static_clearance(x, y, width, height, circles, rects) < radius - OVERLAP_EPS:",
     "if obstacle_clearance(x, y, circles, rects) < radius - OVERLAP_EPS:",
     "wall clip removed from the move (disc_free checks obstacles only)"),
)


def curated_mutants(root: Path = REPO) -> tuple[list[Mutant], list[str]]:
    """The curated mutants that apply to the tree at ``root``, and the ids that do not."""
    found, missing = [], []
    for mid, path, before, after, note in CURATED:
        file = root / path
        source = file.read_text() if file.exists() else ""
        if source.count(before) != 1:
            missing.append(mid)
            continue
        offset = source.index(before)
        found.append(Mutant(mid, path, offset, before, after, "curated",
                            source.count("\n", 0, offset) + 1, note))
    return found, missing


# ---- generated mutants ------------------------------------------------------------------
_CMP_SWAP = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt,
             ast.Eq: ast.NotEq, ast.NotEq: ast.Eq, ast.Is: ast.IsNot, ast.IsNot: ast.Is,
             ast.In: ast.NotIn, ast.NotIn: ast.In}
_BIN_SWAP = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult}
_SKIP_UNDER = (ast.Raise, ast.JoinedStr, ast.Assert)


def _variants(node: ast.AST) -> Iterator[tuple[str, ast.AST]]:
    """(operator name, mutated copy) for each mutation of this one node."""
    if isinstance(node, ast.Compare):
        for k, op in enumerate(node.ops):
            if type(op) in _CMP_SWAP:
                new = copy.deepcopy(node)
                new.ops[k] = _CMP_SWAP[type(op)]()
                yield "cmp", new
    elif isinstance(node, ast.BoolOp):
        new = copy.deepcopy(node)
        new.op = ast.Or() if isinstance(node.op, ast.And) else ast.And()
        yield "and/or", new
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.Not, ast.USub)):
        yield ("drop-not" if isinstance(node.op, ast.Not) else "drop-minus"), node.operand
    elif isinstance(node, ast.BinOp) and type(node.op) in _BIN_SWAP:
        new = copy.deepcopy(node)
        new.op = _BIN_SWAP[type(node.op)]()
        yield "binop", new
    elif isinstance(node, ast.AugAssign) and type(node.op) in _BIN_SWAP:
        new = copy.deepcopy(node)
        new.op = _BIN_SWAP[type(node.op)]()
        yield "augassign", new
    elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
            node.func.id in ("min", "max"):
        new = copy.deepcopy(node)
        new.func.id = "max" if node.func.id == "min" else "min"
        yield "min/max", new
    elif isinstance(node, ast.Constant) and isinstance(node.value, bool):
        yield "true/false", ast.Constant(not node.value)
    elif isinstance(node, ast.Constant) and isinstance(node.value, int):
        yield "int+1", ast.Constant(node.value + 1)
        yield "int-1", ast.Constant(node.value - 1)


def _candidates(tree: ast.Module) -> Iterator[ast.AST]:
    """Nodes inside function bodies, outside error messages, asserts, decorators and
    annotations (tables of module constants and defaults are data, not logic)."""

    def walk(node: ast.AST, in_function: bool) -> Iterator[ast.AST]:
        if isinstance(node, _SKIP_UNDER):
            return
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if node.name == "main":
                return
            for stmt in node.body:
                if isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant):
                    continue   # docstring
                yield from walk(stmt, True)
            return
        if isinstance(node, ast.AnnAssign):
            if node.value is not None:
                yield from walk(node.value, in_function)
            return
        if isinstance(node, ast.arg):
            return
        if in_function:
            yield node
        for child in ast.iter_child_nodes(node):
            yield from walk(child, in_function)

    yield from walk(tree, False)


def _offsets(source: str) -> list[int]:
    """Char offset of the start of each line (1-based line k at index k - 1)."""
    starts, pos = [], 0
    for line in source.splitlines(keepends=True):
        starts.append(pos)
        pos += len(line)
    starts.append(pos)
    return starts


def _char_col(source_line: str, byte_col: int) -> int:
    return len(source_line.encode()[:byte_col].decode())


def generated_mutants(path: str, root: Path = REPO) -> list[Mutant]:
    """Every generated mutant of one file.

    Ids name the file, line, column and length of the node, the operator and the
    variant's number (for a chained comparison, which of its operators).
    """
    source = (root / path).read_text()
    tree = ast.parse(source)
    lines = source.splitlines(keepends=True)
    starts = _offsets(source)
    mutants = []
    for node in _candidates(tree):
        for j, (op, new) in enumerate(_variants(node)):
            l0, l1 = node.lineno, node.end_lineno
            c0 = _char_col(lines[l0 - 1], node.col_offset)
            c1 = _char_col(lines[l1 - 1], node.end_col_offset)
            start, end = starts[l0 - 1] + c0, starts[l1 - 1] + c1
            before = source[start:end]
            text = ast.unparse(new)
            bare = isinstance(node, ast.stmt) or (isinstance(new, ast.Constant)
                                                  and not text.startswith("-"))
            m = Mutant(f"{path}:{l0}:{c0}+{end - start}:{op}:{j}", path, start, before,
                       text if bare else f"({text})", op, l0)
            # a real change (the node's tree differs) that parses on its own; in its
            # place a parenthesised expression or a whole statement is always valid
            mode = "exec" if isinstance(node, ast.stmt) else "eval"
            try:
                parsed = ast.parse(m.after, mode=mode)
            except SyntaxError:
                continue
            if ast.dump(parsed.body[0] if mode == "exec" else parsed.body) != ast.dump(node):
                mutants.append(m)
    return mutants


def core_files(root: Path = REPO, patterns: Sequence[str] = CORE) -> list[str]:
    """The files of the core modules (relative paths, sorted)."""
    files = set()
    for pattern in patterns:
        files.update(p.relative_to(root).as_posix() for p in root.glob(pattern)
                     if p.name != "__init__.py")
    return sorted(files)


# ---- survivors examined by hand ---------------------------------------------------------
#: Survivors examined and found equivalent: no test can tell them from the original,
#: because the behaviour is the same (or differs on a set of inputs of probability zero).
#: Keyed by mutant id; each entry says why. ``--summary`` counts them apart.
EQUIVALENT: dict[str, str] = {
    "legged/ga.py:186:12+1:int+1:0":
        "the tournament's running best starts at -2 instead of -1: `best < 0` holds for "
        "both, so the first draw replaces it either way",
    "legged/evolve.py:108:15+39:min/max:0":
        "one block of genomes instead of one per worker: results do not depend on how "
        "the population is split (by design, tested)",
    "swarm/replicates.py:518:82+2:int-1:1":
        "a git call's timeout of 9 s instead of 10 s",
    "swarm/replicates.py:518:82+2:int+1:0":
        "a git call's timeout of 11 s instead of 10 s",
    "controllers/_motion.py:237:11+1:int-1:1":
        "`k > 2` -> `k > 1` before `k = 2` on integers: k = 2 either way",
    "controllers/_motion.py:175:15+12:cmp:0":
        "`u_sign < 0.5` -> `<= 0.5`: differs only when the uniform draw is exactly 0.5, "
        "one value in 2**53",
    "swarm/kernels/collide.py:143:40+7:cmp:0":
        "the clamp `t > 1.0` -> `t >= 1.0` sets t = 1.0 where it already is 1.0",
    "swarm/kernels/conc.py:101:38+8:cmp:0":
        "`fy > 0` -> `fy >= 0` where fx == 0 only adds the direction (0, 0), which passes "
        "no edge (m = 0) and lookup[0] is -1 for every sector layout",
    "swarm/kernels/conc.py:97:41+1:int+1:0":
        "`puck_sector` returns -2 instead of -1 for a direction behind the robot: every "
        "caller tests `k >= 0`",
    "swarm/kernels/conc.py:317:49+1:int-1:1":
        "an edge span starting left of the arena gets column -1 instead of 0: the gap "
        "before it (`a > pos`) stays empty and its cells are resolved from max(a, pos) = 0, "
        "so the same cells are counted the same way",
    "swarm/kernels/rng.py:173:77+2:drop-minus:0":
        "the NumPy draw helper builds its per-robot prefix table for at least two robots "
        "instead of one (`initial=1`): a longer table of the same values",
    "swarm/kernels/sense.py:193:11+12:binop:0":
        "the zone's near edge shifted by 2e-12 m in the crossing test only: a path that "
        "meets the zone also crosses another edge or ends inside it, and that point counts",
}


# ---- which tests cover which module ----------------------------------------------------
# glob of source files -> globs of test files (first match wins; tests that do not exist
# in the tree are dropped, so files added later are picked up by the globs)
TEST_MAP: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("swarm/kernels/clusters.py", ("tests/swarm/test_cluster*.py", "tests/swarm/test_invariants.py",
                                   "tests/swarm/test_results.py")),
    ("swarm/kernels/rng.py", ("tests/swarm/test_rng*.py", "tests/swarm/test_determinism.py",
                              "tests/swarm/test_batch.py",
                              "tests/legged/test_ga*.py", "tests/controllers/test_behaviour.py")),
    ("swarm/kernels/kinematics.py", ("tests/swarm/test_kinematics.py",
                                     "tests/swarm/test_collisions.py",
                                     "tests/swarm/test_grip.py",
                                     "tests/swarm/test_puck_ahead.py",
                                     "tests/swarm/test_control_period.py",
                                     "tests/swarm/test_invariants.py",
                                     "tests/controllers/test_behaviour.py",
                                     "tests/benchmarks/test_numpy_baseline.py",
                                     "tests/controllers/test_golden_runs.py")),
    ("swarm/kernels/collide.py", ("tests/swarm/test_collisions.py",
                                  "tests/swarm/test_invariants.py",
                                  "tests/swarm/test_sens*.py",
                                  "tests/benchmarks/test_numpy_baseline.py",
                                  "tests/controllers/test_golden_runs.py")),
    ("swarm/kernels/grid.py", ("tests/swarm/test_collisions.py", "tests/swarm/test_invariants.py",
                               "tests/swarm/test_sens*.py", "tests/swarm/test_grip.py",
                               "tests/swarm/test_puck_ahead.py",
                               "tests/swarm/test_conc*.py",
                               "tests/benchmarks/test_numpy_baseline.py",
                               "tests/controllers/test_golden_runs.py")),
    ("swarm/kernels/sense.py", ("tests/swarm/test_sens*.py", "tests/swarm/test_puck_ahead.py",
                                "tests/swarm/test_conc*.py",
                                "tests/swarm/test_control_period.py",
                                "tests/benchmarks/test_numpy_baseline.py",
                                "tests/controllers/test_golden_runs.py")),
    ("swarm/kernels/grip.py", ("tests/swarm/test_grip.py", "tests/swarm/test_invariants.py",
                               "tests/benchmarks/test_numpy_baseline.py",
                               "tests/controllers/test_golden_runs.py")),
    ("swarm/kernels/conc.py", ("tests/swarm/test_conc*.py", "tests/swarm/test_sens*.py",
                               "tests/benchmarks/test_numpy_baseline.py",
                               "tests/controllers/test_golden_runs.py")),
    ("swarm/step.py", ("tests/swarm/test_collisions.py", "tests/swarm/test_invariants.py",
                       "tests/swarm/test_grip.py", "tests/swarm/test_faults.py",
                       "tests/swarm/test_determinism.py", "tests/swarm/test_control_period.py",
                       "tests/benchmarks/test_numpy_baseline.py",
                       "tests/controllers/test_golden_runs.py")),
    ("swarm/replicates.py", ("tests/swarm/test_resume*.py", "tests/swarm/test_replicates.py",
                             "tests/studies/test_studies.py")),
    ("swarm/controller.py", ("tests/controllers/test_check_controller.py",
                             "tests/controllers/test_*.py", "tests/swarm/test_faults.py")),
    ("swarm/*.py", ("tests/swarm/test_*.py",)),
    ("controllers/random_walk_numpy.py", ("tests/swarm/test_batch.py",
                                          "tests/swarm/test_control_period.py",
                                          "tests/controllers/test_*.py")),
    ("controllers/*.py", ("tests/controllers/test_*.py",)),
    ("legged/ga.py", ("tests/legged/test_ga*.py", "tests/legged/test_evolve*.py")),
    ("legged/evolve.py", ("tests/legged/test_evolve*.py", "tests/legged/test_quadruped_evolve.py",
                          "tests/legged/test_stages.py")),
    ("legged/khepera/*.py", ("tests/legged/test_khepera*.py", "tests/legged/test_fitness*.py")),
    ("legged/quadruped/*.py", ("tests/legged/test_quadruped*.py", "tests/legged/test_fitness*.py")),
    ("legged/*.py", ("tests/legged/test_*.py",)),
    ("studies/*.py", ("tests/studies/test_*.py",)),
)


def tests_for(path: str, root: Path = REPO) -> list[str]:
    """The test files (relative, existing in ``root``) that cover source file ``path``,
    in the map's order (most direct first: with ``pytest -x`` a kill comes early)."""
    for pattern, test_globs in TEST_MAP:
        if fnmatch.fnmatch(path, pattern):
            found: list[str] = []
            for g in test_globs:
                found += [p.relative_to(root).as_posix() for p in sorted(root.glob(g))]
            return list(dict.fromkeys(found))
    return []


# ---- running ----------------------------------------------------------------------------
def make_work_tree(dest: Path, root: Path = REPO) -> Path:
    """Copy the git-tracked files of ``root`` (as they are on disk) to ``dest``."""
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=root, capture_output=True,
                            check=True).stdout.decode().split("\0")
    for rel in filter(None, listed):
        src = root / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    return dest


def run_tests(work: Path, tests: Sequence[str], timeout_s: float) -> tuple[str, float, str]:
    """Run pytest on ``tests`` in ``work`` with fresh numba and bytecode caches.

    Returns (outcome, seconds, tail of the output) with outcome "pass", "fail",
    "timeout" or "error" (pytest could not run: internal or usage error, none collected).
    """
    caches = Path(tempfile.mkdtemp(prefix="caches-", dir=work.parent))
    env = dict(os.environ, PYTHONPATH=str(work), NUMBA_CACHE_DIR=str(caches / "numba"),
               PYTHONPYCACHEPREFIX=str(caches / "pyc"))
    env.pop("SWARM_NUMBA_CACHE", None)
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=work, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout_s)
        # 1: a test failed; 2: collection failed (the mutant broke an import)
        outcome = {0: "pass", 1: "fail", 2: "fail"}.get(proc.returncode, "error")
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        outcome = "timeout"
    finally:
        shutil.rmtree(caches, ignore_errors=True)
    return outcome, time.perf_counter() - t0, (out or "")[-1500:]


def content_sha(data: bytes) -> str:
    """The sha256 a result row keeps of its file's content (``file_sha``)."""
    return hashlib.sha256(data).hexdigest()


def run_mutant(m: Mutant, work: Path, timeout_s: float) -> dict:
    """Apply ``m`` to the work tree, run its tests, revert; the result record."""
    target = work / m.path
    original = target.read_bytes()
    mutated = m.apply(original.decode())
    ast.parse(mutated)
    tests = tests_for(m.path, work)
    record = {**dataclasses.asdict(m), "file_sha": content_sha(original),
              "tests": tests}
    if not tests:
        return {**record, "status": "no-tests", "seconds": 0.0, "output": ""}
    try:
        target.write_text(mutated)
        outcome, seconds, tail = run_tests(work, tests, timeout_s)
    finally:
        target.write_bytes(original)
    if target.read_bytes() != original:
        raise RuntimeError(f"{m.path} was not restored")
    status = {"pass": "survived", "fail": "killed", "timeout": "killed",
              "error": "error"}[outcome]
    killed_by = [ln.split(" - ")[0] for ln in tail.splitlines()
                 if ln.startswith(("FAILED ", "ERROR "))]
    return {**record, "status": status, "outcome": outcome, "seconds": round(seconds, 1),
            "killed_by": killed_by, "output": tail if status != "killed" else tail[-400:]}


def load_results(path: Path) -> list[dict]:
    if not path.exists():
        return []
    rows = []
    for line in path.read_text().splitlines():
        if line.strip():
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError:
                pass   # a line cut short by a kill: that mutant runs again
    return rows


def _done_keys(rows: Iterable[dict], retry_survivors: bool = False) -> set[tuple[str, str]]:
    """(id, file sha) of the mutants not to run again: errors always run again, and
    survivors too with ``retry_survivors`` (after tests were added), except those
    examined and listed in ``EQUIVALENT``."""
    again = ("error", "survived") if retry_survivors else ("error",)
    return {(r["id"], r["file_sha"]) for r in rows
            if r.get("status") not in again or r["id"] in EQUIVALENT}


def select(args: argparse.Namespace, root: Path = REPO) -> list[Mutant]:
    mutants: list[Mutant] = []
    if args.curated:
        found, missing = curated_mutants(root)
        for mid in missing:
            print(f"curated mutant {mid}: its text is no longer in the source, skipped",
                  file=sys.stderr)
        mutants += found
    if args.generated:
        files = [f for f in core_files(root) if not args.only or
                 any(fnmatch.fnmatch(f, g) for g in args.only)]
        pool = [m for f in files for m in generated_mutants(f, root)]
        if args.sample is not None and args.sample < len(pool):
            pool = random.Random(args.seed).sample(pool, args.sample)
        mutants += pool
    if args.ids:
        mutants = [m for m in mutants if any(fnmatch.fnmatch(m.id, g) for g in args.ids)]
    return mutants


def summarize(rows: list[dict], root: Path = REPO) -> dict:
    """Score per group (curated, generated) over the latest result of each mutant of the
    current code: rows of a file whose content has changed since they ran are left out
    (``stale``; their ids may name other code now).

    A survivor listed in ``EQUIVALENT`` is counted apart (``equivalent``, with its
    reason); ``score`` is killed / (killed + survived) without them, ``raw_score``
    counts them as survivors."""
    shas: dict[str, str | None] = {}

    def current_sha(path: str) -> str | None:
        if path not in shas:
            p = root / path
            shas[path] = content_sha(p.read_bytes()) if p.exists() else None
        return shas[path]

    latest = {}
    stale = set()
    for r in rows:
        if r.get("file_sha") == current_sha(r["path"]):
            latest[r["id"]] = r
        else:
            stale.add((r["id"], r.get("file_sha")))
    groups: dict[str, dict] = {}
    for r in latest.values():
        g = groups.setdefault("curated" if r["kind"] == "curated" else "generated",
                              {"killed": 0, "survived": 0, "equivalent": 0, "other": 0,
                               "survivors": [], "equivalents": []})
        status = r["status"]
        if status == "survived" and r["id"] in EQUIVALENT:
            status = "equivalent"
        if status in ("killed", "survived", "equivalent"):
            g[status] += 1
        else:
            g["other"] += 1
        keep = {k: r[k] for k in ("id", "path", "line", "before", "after", "tests")}
        if status == "survived":
            g["survivors"].append(keep)
        elif status == "equivalent":
            g["equivalents"].append({**keep, "why": EQUIVALENT[r["id"]]})
    for g in groups.values():
        n = g["killed"] + g["survived"]
        g["score"] = round(g["killed"] / n, 4) if n else None
        n_raw = n + g["equivalent"]
        g["raw_score"] = round(g["killed"] / n_raw, 4) if n_raw else None
    return {"groups": groups, "mutants": len(latest), "stale": len(stale)}


def markdown(summary: dict) -> str:
    lines = ["| group | killed | survived | equivalent | other | score | raw score |",
             "|---|---|---|---|---|---|---|"]
    for name, g in sorted(summary["groups"].items()):
        pct = ["-" if v is None else f"{100 * v:.1f} %" for v in (g["score"], g["raw_score"])]
        lines.append(f"| {name} | {g['killed']} | {g['survived']} | {g['equivalent']} | "
                     f"{g['other']} | {pct[0]} | {pct[1]} |")
    lines += ["", "Survivors:", ""]
    for name, g in sorted(summary["groups"].items()):
        for m in g["survivors"]:
            lines.append(f"- `{m['id']}` ({name}): `{m['before']}` -> `{m['after']}`")
    lines += ["", "Equivalent:", ""]
    for _, g in sorted(summary["groups"].items()):
        for m in g["equivalents"]:
            lines.append(f"- `{m['id']}`: `{m['before']}` -> `{m['after']}`: {m['why']}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--curated", action="store_true", help="the curated mutants")
    ap.add_argument("--generated", action="store_true", help="mutants generated from the core")
    ap.add_argument("--only", nargs="*", help="globs of core files to mutate (generated)")
    ap.add_argument("--ids", nargs="*", help="globs of mutant ids to keep")
    ap.add_argument("--sample", type=int, help="a random subset of N generated mutants")
    ap.add_argument("--seed", type=int, default=0, help="seed of --sample")
    ap.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT_S, help="seconds per mutant")
    ap.add_argument("--out", type=Path, default=RESULTS, help="JSON-lines results (appended)")
    ap.add_argument("--workdir", type=Path, help="where the private copy goes (default: tmp)")
    ap.add_argument("--no-baseline", action="store_true",
                    help="skip checking that the selected tests pass unmutated")
    ap.add_argument("--retry-survivors", action="store_true",
                    help="run the survivors of --out again (e.g. after adding tests)")
    ap.add_argument("--list", action="store_true", help="print the mutants, run nothing")
    ap.add_argument("--summary", action="store_true",
                    help="collate --out into benchmarks/results/mutation.json and print it")
    args = ap.parse_args(argv)

    if args.summary:
        summary = summarize(load_results(args.out))
        SUMMARY.write_text(json.dumps(summary, indent=2) + "\n")
        print(markdown(summary))
        return 0
    if not (args.curated or args.generated):
        ap.error("choose --curated and/or --generated (or --summary)")
    mutants = select(args)
    if args.list:
        for m in mutants:
            print(f"{m.id}\t{m.before!r} -> {m.after!r}")
        print(f"{len(mutants)} mutants", file=sys.stderr)
        return 0
    done = _done_keys(load_results(args.out), args.retry_survivors)
    base = Path(tempfile.mkdtemp(prefix="swarm-mutation-", dir=args.workdir))
    try:
        work = make_work_tree(base / "tree")
        todo = [m for m in mutants
                if (m.id, content_sha((work / m.path).read_bytes())) not in done]
        print(f"{len(mutants)} mutants, {len(mutants) - len(todo)} already done", flush=True)
        if todo and not args.no_baseline:
            tests = sorted({t for m in todo for t in tests_for(m.path, work)})
            outcome, seconds, tail = run_tests(work, tests, args.timeout * 2)
            print(f"baseline ({len(tests)} test files): {outcome} in {seconds:.0f} s", flush=True)
            if outcome != "pass":
                print(tail, file=sys.stderr)
                return 2
        args.out.parent.mkdir(parents=True, exist_ok=True)
        for k, m in enumerate(todo, 1):
            rec = run_mutant(m, work, args.timeout)
            with args.out.open("a") as f:
                f.write(json.dumps(rec) + "\n")
            print(f"[{k}/{len(todo)}] {rec['status']:8s} {rec['seconds']:6.0f} s  {m.id}",
                  flush=True)
    finally:
        shutil.rmtree(base, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
