"""Where the compiled step spends its time, line by line: ``perf`` samples of a run (or,
with ``--instructions``, callgrind's count of every instruction), put on the source lines
of the numba code they fell in.

    python benchmarks/profile_lines.py                                   # canonical, random_walk
    python benchmarks/profile_lines.py --controller immune_amygdala_advisor --seconds 30
    python benchmarks/profile_lines.py --robots 10000 --set time.limit_s=30 --out /tmp/p.json
    python benchmarks/profile_lines.py --instructions --set time.limit_s=600  # exact counts
    python benchmarks/profile_lines.py --instructions --misses --robots 10000 \
        --set pucks.grid_rows=250 --set pucks.grid_cols=400 --set time.limit_s=6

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

With ``--instructions`` the second child runs ``--runs`` whole runs (no warm-up, no time
budget) under valgrind's callgrind instead, and every executed instruction is counted
on its line: exact and deterministic, the same on a quiet machine and a busy one, so
two versions of a kernel compare by counts where timings would drown in noise (an
instruction is not a nanosecond: a cache miss costs hundreds of cycles and counts
once). ``--misses`` counts those instead: the data reads that miss a simulated L2 of
this machine's size (callgrind's cache simulation; exact for the simulated cache, a
model of the real one), line by line, for large worlds whose cost is memory. Callgrind
slows the child about fifty times (a hundred with the cache simulation); code outside
the loaded numba functions (numba's loading, Python) is listed apart, by symbol, as
with perf. Both children are told the CPU to build for (``NUMBA_CPU_NAME``,
``NUMBA_CPU_FEATURES``): valgrind shows its guest another one, and numba would otherwise
recompile the engine under valgrind for that CPU. It is this machine's CPU, less the
instruction sets valgrind cannot run (AVX-512 on recent x86: the host's own build then
dies of an illegal instruction under valgrind); ``cpu_for`` says which.

Read the numbers as shares of the samples in compiled code. They are samples, so a
line's share is known to about sqrt(count) samples, and an expensive instruction's cost
can land on the one after it; lines of inlined code keep their own file and line. Time
in the C library (``exp``, ``sincos``, ``atan2``) called from compiled code is listed
apart, by symbol. The code is built with line tables but otherwise as an ordinary run
builds it (``ordinary_build``: numba's debug mode alone would also mark every function
``noinline`` and check bounds, and its code ran 1.55x the instructions), so the shares
are those of an ordinary run. The debug cache (``swarm-profile-lines-cache`` in the
temporary directory) may be deleted at any time; it is rebuilt on the next profile.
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
TOOLS = ("nm", "addr2line", "readelf")   # and perf, or valgrind with --instructions
# --misses: callgrind's cache simulation with this machine's per-core data caches, read
# from sysfs (``per_core_caches``); a read that misses L2 goes to the shared L3 or memory.
# Where sysfs does not say: a Zen 2 core's (32 KiB 8-way L1d, 512 KiB 8-way L2)
FALLBACK_CACHES = {"L1": (32 * 1024, 8, 64), "L2": (512 * 1024, 8, 64)}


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


def ordinary_build() -> None:
    """Compile with line tables but otherwise as an ordinary run does, and put every line
    in its own file. Numba's debug mode also marks every function ``noinline``, turns
    bounds checks on and extends variable lifetimes: its code ran 1.55x the instructions
    of the ordinary build (random_walk's canonical run), every small helper (``min``,
    ``max``, ``int``) a call. Here the functions inline as they would and the flags are
    the ordinary ones. And numba gives each line only a number, in the file of the
    function being compiled: the kernels it inlines itself (``inline='always'``, and the
    ``inlining.inlined`` forms the step loop calls) would be read as lines of the loop's
    file. Each line is placed in a scope of its own file instead (a
    ``DILexicalBlockFile``)."""
    from numba.core import config, cpu, debuginfo, lowering

    finalize = cpu.CPUTargetOptions.finalize
    pre_lower = lowering.Lower.pre_lower
    lower_inst = lowering.Lower.lower_inst

    def ordinary_flags(self: Any, flags: Any, options: Any) -> None:
        explicit = {name: flags.is_set(name) for name in ("boundscheck", "dbg_extend_lifetimes")}
        finalize(self, flags, options)
        if not explicit["boundscheck"]:
            flags.boundscheck = False
        if not explicit["dbg_extend_lifetimes"]:
            flags.dbg_extend_lifetimes = config.EXTEND_VARIABLE_LIFETIMES

    def inlinable(self: Any) -> None:
        self.debuginfo.line_file = None
        pre_lower(self)
        self.builder.function.attributes.discard("noinline")

    def in_its_file(self: Any, inst: Any) -> Any:
        self.debuginfo.line_file = getattr(self.loc, "filename", None)
        return lower_inst(self, inst)

    def location(self: Any, line: int) -> Any:
        scope = self.subprograms[-1]
        path = getattr(self, "line_file", None)
        if path and os.path.abspath(path) != self.filepath:
            path = os.path.abspath(path)
            scope = self.module.add_debug_info("DILexicalBlockFile", {
                "scope": scope, "discriminator": 0,
                "file": self.module.add_debug_info("DIFile", {
                    "directory": os.path.dirname(path), "filename": os.path.basename(path)})})
        return self.module.add_debug_info("DILocation", {"line": line, "column": 1,
                                                         "scope": scope})

    cpu.CPUTargetOptions.finalize = ordinary_flags
    lowering.Lower.pre_lower = inlinable
    lowering.Lower.lower_inst = in_its_file
    debuginfo.DIBuilder._di_location = location


def child(args: argparse.Namespace, workdir: Path) -> None:
    ordinary_build()
    captured = capture_object_code() if not args.warm_only else {}
    sys.path.insert(0, str(ROOT))
    import swarm

    scenario = swarm.canonical_scenario() if args.robots == 0 else \
        swarm.constant_density_scenario(args.robots)
    scenario = swarm.apply_overrides(scenario, args.set)
    if args.warm_only or not args.instructions:   # counted instructions need no warm caches
        warm = min(60.0, scenario.time.limit_s)
        swarm.run(swarm.apply_overrides(scenario, [f"time.limit_s={warm}"]), args.controller,
                  seed=0)
    if args.warm_only:
        return
    runs, t0 = 0, time.perf_counter()
    while runs < args.runs if args.instructions else time.perf_counter() - t0 < args.seconds:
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


def locate(samples: list[tuple[int, str, int]], ranges: list[tuple[int, int, str, str, int]]
           ) -> tuple[collections.Counter, collections.Counter]:
    """Samples (address, symbol the profiler gave it, weight) summed by (function range,
    offset in its section) when they fall in a loaded function, else by that symbol."""
    starts = [r[0] for r in ranges]
    in_code: collections.Counter = collections.Counter()
    elsewhere: collections.Counter = collections.Counter()
    for ip, symbol, weight in samples:
        k = bisect.bisect_right(starts, ip) - 1
        if k >= 0 and ip < ranges[k][1]:
            in_code[(k, ip - ranges[k][0] + ranges[k][4])] += weight
        else:
            elsewhere[symbol] += weight
    return in_code, elsewhere


def perf_samples(perf_data: Path) -> list[tuple[int, str, int]]:
    """(address, symbol, 1) of every sample ``perf record`` took."""
    script = subprocess.run(["perf", "script", "-i", str(perf_data), "-F", "ip,sym"],
                            capture_output=True, text=True, check=True).stdout
    samples = []
    for line in script.splitlines():
        parts = line.split(None, 1)
        if parts:
            samples.append((int(parts[0], 16), parts[1].strip() if len(parts) > 1 else "?", 1))
    return samples


def callgrind_costs(text: str, event: str = "Ir") -> list[tuple[int, str, int]]:
    """(instruction address, function, count of ``event`` there) from a callgrind
    profile written with ``--dump-instr=yes --dump-line=no`` (positions: instr); the
    events are named on its ``events:`` line (``Ir`` instructions; with the cache
    simulation also ``D1mr``, ``DLmr``, ...).

    A cost line is ``position cost...``, the position absolute (``0x...``), relative to
    the previous line's (``+n``, ``-n``) or the same (``*``); trailing zero costs may be
    left out. The line after ``calls=`` is the call's inclusive cost, at the call site: it
    moves the position but is not the site's own cost. Function names are compressed to
    ``(id)`` after their first use."""
    names: dict[str, str] = {}
    fn, pos, after_call = "?", 0, False
    column = 0
    costs = []
    for line in text.splitlines():
        if not line or line[0] in "#":
            continue
        if line.startswith("events:"):
            column = line.split()[1:].index(event)
            continue
        head = line[0]
        if head == "0" or head in "+-*":
            at, _, rest = line.partition(" ")
            if at == "*":
                pass
            elif head == "+":
                pos += int(at[1:], 0)
            elif head == "-":
                pos -= int(at[1:], 0)
            else:
                pos = int(at, 16)
            if after_call:
                after_call = False
            elif rest:
                fields = rest.split()
                if column < len(fields) and fields[column] != "0":
                    costs.append((pos, fn, int(fields[column])))
        elif line.startswith("fn="):
            ref, _, name = line[3:].partition(" ")
            if name:
                names[ref] = name
            fn = names.get(ref, ref) if ref.startswith("(") else line[3:]
        elif line.startswith("calls="):
            after_call = True
    return costs


def attribute(samples: list[tuple[int, str, int]], libs: list[dict]) -> dict:
    ranges = function_ranges(libs)
    total = sum(w for _, _, w in samples)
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
    unit = result.get("unit", "samples")
    print(f"{result['samples']} {unit}, {n} in compiled code "
          f"({n / max(result['samples'], 1):.1%}); elsewhere, by symbol:")
    for sym, k in result["elsewhere"][:8]:
        print(f"  {k / result['samples']:6.1%}  {sym}")
    print(f"\nshare of the compiled code's {unit}, by innermost function:")
    for fn, k in result["functions"][:top]:
        print(f"  {k / n:6.1%}  {fn}")
    print("\nby source line:")
    for loc, k in result["lines"][:top]:
        print(f"  {k / n:6.1%}  {short_path(loc):42s} {source_of(loc)[:80]}")


# ---- the parent ----------------------------------------------------------------------

def per_core_caches(sysfs: Path = Path("/sys/devices/system/cpu/cpu0/cache")
                    ) -> dict[str, tuple[int, int, int]]:
    """(bytes, ways, line bytes) of the first core's L1 data cache and L2, as callgrind's
    ``--D1`` and ``--LL`` take them; ``FALLBACK_CACHES`` for what sysfs does not list."""
    found = dict(FALLBACK_CACHES)
    for index in sorted(sysfs.glob("index*")):
        try:
            level = int((index / "level").read_text())
            kind = (index / "type").read_text().strip()
            size = (index / "size").read_text().strip()
            ways = int((index / "ways_of_associativity").read_text())
            line = int((index / "coherency_line_size").read_text())
        except (OSError, ValueError):
            continue
        scale = {"K": 1024, "M": 1024 ** 2}.get(size[-1:], 1)
        nbytes = int(size.rstrip("KM")) * scale
        if (level, kind) in ((1, "Data"), (2, "Unified")):
            found[f"L{level}"] = (nbytes, ways, line)
    return found


def host_cpu(runnable_by_valgrind: bool = False) -> dict[str, str]:
    """``NUMBA_CPU_NAME`` and ``NUMBA_CPU_FEATURES`` naming this machine's CPU, unless
    set already. Valgrind shows its guest another CPU (``haswell`` for a ``znver2``):
    numba, whose cache is keyed by the CPU, would miss the cache the first child filled,
    recompile everything under valgrind, and the code counted would be that CPU's build.
    With ``runnable_by_valgrind`` every feature the guest lacks is turned off (``cpu_for``)."""
    from llvmlite import binding

    name = os.environ.get("NUMBA_CPU_NAME", binding.get_host_cpu_name())
    features = os.environ.get("NUMBA_CPU_FEATURES", binding.get_host_cpu_features().flatten())
    if runnable_by_valgrind and "NUMBA_CPU_FEATURES" not in os.environ:
        probe = subprocess.run(["valgrind", "-q", sys.executable, "-c",
                                "from llvmlite import binding as b; "
                                "print(b.get_host_cpu_features().flatten())"],
                               capture_output=True, text=True, check=True)
        features = cpu_for(features, probe.stdout.split()[-1])
    return {"NUMBA_CPU_NAME": name, "NUMBA_CPU_FEATURES": features}


def cpu_for(host: str, guest: str) -> str:
    """The host's LLVM feature string (``+avx2,-avx512f,...``) less every feature that
    ``guest`` does not have: code built for it runs on both."""
    has = {f[1:] for f in guest.split(",") if f.startswith("+")}
    return ",".join(f if f[0] == "-" or f[1:] in has else "-" + f[1:]
                    for f in host.split(",") if f)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--controller", default="random_walk")
    ap.add_argument("--robots", type=int, default=0,
                    help="0: the canonical scenario; else that many robots at its density")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scenario override, e.g. time.limit_s=30 (repeatable)")
    ap.add_argument("--seconds", type=float, default=20.0, help="profiled run time")
    ap.add_argument("--frequency", type=int, default=4999, help="samples per second")
    ap.add_argument("--instructions", action="store_true",
                    help="count every instruction with valgrind's callgrind instead of sampling")
    ap.add_argument("--misses", action="store_true",
                    help="with --instructions: count the data reads that miss a simulated "
                         "L2 cache of this machine's size (callgrind's cache simulation) "
                         "instead of instructions")
    ap.add_argument("--runs", type=int, default=1,
                    help="whole runs counted with --instructions (seeds 1, 2, 3, 1, ...)")
    ap.add_argument("--top", type=int, default=40)
    ap.add_argument("--out", type=Path, help="JSON of every function's and line's samples")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--warm-only", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--workdir", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args, args.workdir)
        return
    if args.runs < 1:
        sys.exit(f"--runs must be >= 1 (got {args.runs})")
    if args.misses and not args.instructions:
        sys.exit("--misses needs --instructions (it counts under callgrind)")
    tools = TOOLS + (("valgrind",) if args.instructions else ("perf",))
    missing = [t for t in tools if shutil.which(t) is None]
    if missing:
        sys.exit(f"profile_lines needs {', '.join(missing)} on the PATH "
                 "(Linux perf or valgrind, binutils)")
    caches = per_core_caches() if args.misses else None   # simulated with --misses
    env = dict(os.environ, NUMBA_DEBUGINFO="1", NUMBA_CACHE_DIR=str(CACHE),
               **host_cpu(runnable_by_valgrind=args.instructions))
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        base = [sys.executable, __file__, "--child", "--workdir", str(work),
                "--controller", args.controller, "--robots", str(args.robots),
                "--seconds", str(args.seconds), "--runs", str(args.runs)] + \
            [f"--set={kv}" for kv in args.set] + (["--instructions"] if args.instructions else [])
        subprocess.run(base + ["--warm-only"], env=env, check=True)   # fills the debug cache
        data = work / ("callgrind.out" if args.instructions else "perf.data")
        if args.instructions:
            cache = ["--cache-sim=yes"] + [f"--{flag}={','.join(map(str, caches[level]))}"
                                           for flag, level in (("D1", "L1"), ("LL", "L2"))] \
                if args.misses else []
            rec = subprocess.run(["valgrind", "--tool=callgrind", "--dump-instr=yes",
                                  "--dump-line=no", f"--callgrind-out-file={data}", "-q"]
                                 + cache + base, env=env)
        else:
            rec = subprocess.run(["perf", "record", "-q", "-e", "cpu-clock", "-F",
                                  str(args.frequency), "-o", str(data), "--"] + base, env=env)
        if rec.returncode != 0 or not (work / "libs.json").exists():
            sys.exit("valgrind failed; see its output above" if args.instructions else
                     "perf record failed: sampling needs kernel.perf_event_paranoid <= 2 "
                     "for one's own processes (or root); see `perf record` above")
        meta = json.loads((work / "libs.json").read_text())
        samples = callgrind_costs(data.read_text(), "DLmr" if args.misses else "Ir") \
            if args.instructions else perf_samples(data)
        result = attribute(samples, meta["libs"])
    unit = "simulated L2 read misses" if args.misses else \
        "instructions" if args.instructions else "samples"
    if args.misses:
        unit += f" ({caches['L2'][0] // 1024} KiB, {caches['L2'][1]}-way)"
    result.update(unit=unit,
                  controller=args.controller, robots=args.robots or "canonical", set=args.set,
                  seconds=args.seconds, runs=meta["runs"],
                  command="python benchmarks/profile_lines.py " + " ".join(sys.argv[1:]))
    report(result, args.top)
    if args.out:
        args.out.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
