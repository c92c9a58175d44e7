"""Where the compiled step spends its time, line by line: ``perf`` samples of a run, put
on the source lines of the numba code they fell in.

    python benchmarks/profile_lines.py                                   # canonical, random_walk
    python benchmarks/profile_lines.py --controller immune_amygdala_advisor --seconds 30
    python benchmarks/profile_lines.py --robots 10000 --set time.limit_s=30 --out /tmp/p.json

A developer's tool beside ``bench_stages`` (which times whole stages): it needs Linux
``perf`` (sampling the CPU clock, so it works in VMs without hardware counters) and
binutils' ``nm`` and ``addr2line``. How it works:

1. A child process compiles the engine with line tables (``NUMBA_DEBUGINFO=1``) into a
   numba cache of its own (a directory under the system's temporary one, so the debug
   builds never mix with the ordinary cache), and runs a short warm-up.
2. A second child, under ``perf record -e cpu-clock``, loads that cache, keeping each
   library's object code as numba loads it, runs the scenario for ``--seconds``, and
   writes the object files and the addresses their functions were loaded at.
3. Each sample's instruction address is found in a loaded function and turned into a
   source line with ``addr2line`` on the object file; samples are counted per line and
   per innermost function (the numba function whose code the line is in, after
   inlining).

Read the numbers as shares of the samples in compiled code. They are samples, so a
line's share is known to about sqrt(count) samples, and an expensive instruction's cost
can land on the one after it; lines of inlined code keep their own file and line. Time
in the C library (``exp``, ``sincos``, ``atan2``) called from compiled code is listed
apart, by symbol. Built with line tables the code is the same optimised code (numba
keeps its optimisation level), so the shares are those of an ordinary run. The debug
cache (``swarm-profile-lines-cache`` in the temporary directory) may be deleted at any
time; it is rebuilt on the next profile.
"""

from __future__ import annotations

import argparse
import bisect
import collections
import json
import linecache
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
CACHE = Path(tempfile.gettempdir()) / "swarm-profile-lines-cache"
TOOLS = ("perf", "nm", "addr2line", "readelf")


# ---- the profiled child ---------------------------------------------------------------

def capture_object_code() -> dict[int, tuple[Any, bytes]]:
    """Keep the object code of every numba library loaded from the cache from now on
    (numba hands it to LLVM and drops it)."""
    from numba.core import codegen

    captured: dict[int, tuple[Any, bytes]] = {}
    unserialize = codegen.CPUCodeLibrary._unserialize.__func__

    def keeping(cls: Any, cg: Any, state: tuple) -> Any:
        lib = unserialize(cls, cg, state)
        if state[1] == "object":
            captured[id(lib)] = (lib, bytes(state[2][0]))
        return lib

    codegen.CPUCodeLibrary._unserialize = classmethod(keeping)
    return captured


def child(args: argparse.Namespace, workdir: Path) -> None:
    captured = capture_object_code() if not args.warm_only else {}
    sys.path.insert(0, str(ROOT))
    import swarm

    scenario = swarm.canonical_scenario() if args.robots == 0 else \
        swarm.constant_density_scenario(args.robots)
    scenario = swarm.apply_overrides(scenario, args.set)
    warm = min(60.0, scenario.time.limit_s)
    swarm.run(swarm.apply_overrides(scenario, [f"time.limit_s={warm}"]), args.controller, seed=0)
    if args.warm_only:
        return
    runs, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < args.seconds:
        swarm.run(scenario, args.controller, seed=1 + runs % 3)
        runs += 1
    libs = []
    for k, (lib, obj) in enumerate(captured.values()):
        path = workdir / f"lib{k}.o"
        path.write_bytes(obj)
        engine = lib._codegen._engine
        addresses = {}
        for fn in lib._shared_module.functions:
            if not fn.is_declaration:
                address = engine.get_function_address(fn.name)
                if address:
                    addresses[fn.name] = address
        libs.append({"object": str(path), "addresses": addresses})
    (workdir / "libs.json").write_text(json.dumps({"runs": runs, "libs": libs}))


# ---- attribution ---------------------------------------------------------------------

def function_ranges(libs: list[dict]) -> list[tuple[int, int, str, str, int]]:
    """(start, end, object, function, offset in its section) of every function loaded,
    sorted by start: the object's symbol offsets placed at the load address of one of
    its functions (all of a library's code is in one section, loaded in one piece)."""
    ranges = []
    for lib in libs:
        listing = subprocess.run(["nm", "-S", "--defined-only", lib["object"]],
                                 capture_output=True, text=True, check=True).stdout
        symbols = {}
        for line in listing.splitlines():
            parts = line.split()
            if len(parts) == 4 and parts[2] in "tTW":
                symbols[parts[3]] = (int(parts[0], 16), int(parts[1], 16))
        base = next((a - symbols[n][0] for n, a in lib["addresses"].items() if n in symbols),
                    None)
        if base is None:
            continue
        for name, (offset, size) in symbols.items():
            ranges.append((base + offset, base + offset + size, lib["object"], name, offset))
    ranges.sort()
    return ranges


def code_section(obj: str) -> str:
    """The object's code section (numba builds with the large code model: ``.ltext``)."""
    heads = subprocess.run(["readelf", "-S", "-W", obj], capture_output=True, text=True).stdout
    return ".ltext" if " .ltext " in heads else ".text"


def numba_name(mangled: str) -> str:
    """``swarm.kernels.grid.cell_range`` from numba's mangled symbol."""
    if not mangled.startswith("_ZN"):
        return mangled[:60]
    parts, i = [], 3
    while i < len(mangled) and mangled[i].isdigit():
        j = i
        while mangled[j].isdigit():
            j += 1
        n = int(mangled[i:j])
        parts.append(mangled[j:j + n])
        i = j + n
    return ".".join(parts)


def locate(samples: list[tuple[int, str]], ranges: list[tuple[int, int, str, str, int]]
           ) -> tuple[collections.Counter, collections.Counter]:
    """Samples (address, symbol perf gave it) counted by (function range, offset in its
    section) when they fall in a loaded function, else by perf's symbol."""
    starts = [r[0] for r in ranges]
    in_code: collections.Counter = collections.Counter()
    elsewhere: collections.Counter = collections.Counter()
    for ip, symbol in samples:
        k = bisect.bisect_right(starts, ip) - 1
        if k >= 0 and ip < ranges[k][1]:
            in_code[(k, ip - ranges[k][0] + ranges[k][4])] += 1
        else:
            elsewhere[symbol] += 1
    return in_code, elsewhere


def attribute(perf_data: Path, libs: list[dict]) -> dict:
    ranges = function_ranges(libs)
    script = subprocess.run(["perf", "script", "-i", str(perf_data), "-F", "ip,sym"],
                            capture_output=True, text=True, check=True).stdout
    samples = []
    for line in script.splitlines():
        parts = line.split(None, 1)
        if parts:
            samples.append((int(parts[0], 16), parts[1].strip() if len(parts) > 1 else "?"))
    total = len(samples)
    in_code, elsewhere = locate(samples, ranges)
    by_object: dict[str, list[tuple[int, int]]] = collections.defaultdict(list)
    for (k, offset), n in in_code.items():
        by_object[ranges[k][2]].append((offset, n))
    lines: collections.Counter = collections.Counter()
    functions: collections.Counter = collections.Counter()
    for obj, hits in by_object.items():
        section = code_section(obj)
        out = subprocess.run(["addr2line", "-a", "-f", "-e", obj, "-j", section]
                             + [hex(o) for o, _ in hits],
                             capture_output=True, text=True, check=True).stdout.splitlines()
        where = {}
        for i in range(0, len(out) - 2, 3):   # address, function, file:line
            where[int(out[i], 16)] = (out[i + 1], out[i + 2].split(" ")[0])
        for offset, n in hits:
            fn, loc = where.get(offset, ("?", "?:?"))
            functions[numba_name(fn)] += n
            lines[loc] += n
    n_code = sum(in_code.values())
    return {"samples": total, "in_compiled_code": n_code,
            "functions": functions.most_common(), "lines": lines.most_common(),
            "elsewhere": elsewhere.most_common(15)}


def source_of(loc: str) -> str:
    path, _, line = loc.rpartition(":")
    return linecache.getline(path, int(line)).strip() if line.isdigit() else ""


def short_path(loc: str) -> str:
    return re.sub(rf"^{re.escape(str(ROOT))}/", "", loc)


def report(result: dict, top: int) -> None:
    n = result["in_compiled_code"]
    print(f"{result['samples']} samples, {n} in compiled code "
          f"({n / max(result['samples'], 1):.1%}); elsewhere, by symbol:")
    for sym, k in result["elsewhere"][:8]:
        print(f"  {k / result['samples']:6.1%}  {sym}")
    print("\nshare of the compiled code's samples, by innermost function:")
    for fn, k in result["functions"][:top]:
        print(f"  {k / n:6.1%}  {fn}")
    print("\nby source line:")
    for loc, k in result["lines"][:top]:
        print(f"  {k / n:6.1%}  {short_path(loc):42s} {source_of(loc)[:80]}")


# ---- the parent ----------------------------------------------------------------------

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--controller", default="random_walk")
    ap.add_argument("--robots", type=int, default=0,
                    help="0: the canonical scenario; else that many robots at its density")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scenario override, e.g. time.limit_s=30 (repeatable)")
    ap.add_argument("--seconds", type=float, default=20.0, help="profiled run time")
    ap.add_argument("--frequency", type=int, default=4999, help="samples per second")
    ap.add_argument("--top", type=int, default=40)
    ap.add_argument("--out", type=Path, help="JSON of every function's and line's samples")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--warm-only", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--workdir", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args, args.workdir)
        return
    missing = [t for t in TOOLS if shutil.which(t) is None]
    if missing:
        sys.exit(f"profile_lines needs {', '.join(missing)} on the PATH (Linux perf, binutils)")
    env = dict(os.environ, NUMBA_DEBUGINFO="1", NUMBA_CACHE_DIR=str(CACHE))
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        base = [sys.executable, __file__, "--child", "--workdir", str(work),
                "--controller", args.controller, "--robots", str(args.robots),
                "--seconds", str(args.seconds)] + [f"--set={kv}" for kv in args.set]
        subprocess.run(base + ["--warm-only"], env=env, check=True)   # fills the debug cache
        data = work / "perf.data"
        rec = subprocess.run(["perf", "record", "-q", "-e", "cpu-clock", "-F",
                              str(args.frequency), "-o", str(data), "--"] + base, env=env)
        if rec.returncode != 0 or not (work / "libs.json").exists():
            sys.exit("perf record failed: sampling needs kernel.perf_event_paranoid <= 2 "
                     "for one's own processes (or root); see `perf record` above")
        meta = json.loads((work / "libs.json").read_text())
        result = attribute(data, meta["libs"])
    result.update(controller=args.controller, robots=args.robots or "canonical", set=args.set,
                  seconds=args.seconds, runs=meta["runs"],
                  command="python benchmarks/profile_lines.py " + " ".join(sys.argv[1:]))
    report(result, args.top)
    if args.out:
        args.out.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
