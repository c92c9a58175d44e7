"""profile_lines' bookkeeping: numba's symbol names, samples placed in loaded functions,
callgrind's instruction counts read back, and the profiled build (inlined as an ordinary
build, each line in its own file)."""

import os
import subprocess
import sys
from pathlib import Path

from benchmarks.profile_lines import (
    FALLBACK_CACHES,
    callgrind_costs,
    cpu_for,
    locate,
    numba_name,
    per_core_caches,
)


def test_numba_names_read_the_module_path_and_function_of_a_mangled_symbol():
    mangled = ("_ZN5swarm7kernels4grid10cell_rangeB3v47B42c8tJTC_2fWwGaMLSgd6CjA4xXKR0tsqKIYSQ"
               "ssrQkAEddd5ArrayIdLi1E1C7mutable7alignedExx")
    assert numba_name(mangled) == "swarm.kernels.grid.cell_range"
    assert numba_name("_ZN11controllers11random_walk6decideB2v1E") == \
        "controllers.random_walk.decide"
    assert numba_name("__sincos_fma") == "__sincos_fma"


def test_samples_land_in_the_function_whose_range_holds_them_at_its_section_offset():
    # f loaded at 100..200 from section offset 16, g at 300..350 from offset 0
    ranges = [(100, 200, "a.o", "f", 16), (300, 350, "a.o", "g", 0)]
    samples = [(100, "?", 1), (199, "?", 1), (200, "libm", 1), (320, "?", 1),
               (50, "python", 1), (320, "?", 1)]
    in_code, elsewhere = locate(samples, ranges)
    assert in_code == {(0, 16): 1, (0, 115): 1, (1, 20): 2}   # 199 - 100 + 16 = 115
    assert elsewhere == {"libm": 1, "python": 1}              # 200 is past f's last byte
    # weighted samples (instruction counts) add their weights
    in_code, elsewhere = locate([(101, "?", 7), (101, "?", 5), (60, "libc", 9)], ranges)
    assert in_code == {(0, 17): 12} and elsewhere == {"libc": 9}


CALLGRIND = """# callgrind format
version: 1
positions: instr
events: Ir
summary: 1234

ob=(1) /usr/lib/libm.so.6
fl=(1) ./s_sin.c
fn=(7) __sin_fma
0x1000 3
+4 2
* 1
fn=(8) 0x7f0000000000
0x7f0000000000 10
+16 4
calls=2 0x1000
+3 500
+2 6
fn=(7)
0x1010 8
-12 1
"""


def test_the_counted_build_drops_the_features_valgrind_lacks_and_keeps_the_rest():
    host = "+64bit,+avx2,+avx512f,+avx512vl,-sse4a,+fma,+gfni"
    guest = "+64bit,+avx2,-avx512f,-avx512vl,+sse4a,+fma,-gfni"
    # what the host lacks stays off even where the guest has it (sse4a)
    assert cpu_for(host, guest) == "+64bit,+avx2,-avx512f,-avx512vl,-sse4a,+fma,-gfni"
    assert cpu_for(host, host) == host


def test_the_simulated_caches_are_read_from_sysfs_with_a_fallback(tmp_path):
    def index(k, level, kind, size, ways):
        d = tmp_path / f"index{k}"
        d.mkdir()
        for name, value in (("level", level), ("type", kind), ("size", size),
                            ("ways_of_associativity", ways), ("coherency_line_size", 64)):
            (d / name).write_text(f"{value}\n")

    index(0, 1, "Data", "48K", 12)
    index(1, 1, "Instruction", "32K", 8)
    index(2, 2, "Unified", "1024K", 16)
    index(3, 3, "Unified", "32M", 16)
    assert per_core_caches(tmp_path) == {"L1": (48 * 1024, 12, 64), "L2": (1024 ** 2, 16, 64)}
    assert per_core_caches(tmp_path / "absent") == FALLBACK_CACHES


def test_callgrind_costs_read_positions_names_and_skip_the_inclusive_cost_of_calls():
    # by hand: __sin_fma 0x1000 (3), 0x1004 (2, then 1 more at the same address); the
    # JIT function 0x7f..00 (10), +16 (4); the call line at +3 = 0x...13 carries the
    # callee's inclusive 500, not the site's own cost; +2 = 0x...15 (6); back in __sin_fma
    # (its name given once, then by id) 0x1010 (8) and 0x1010 - 12 = 0x1004 (1)
    assert callgrind_costs(CALLGRIND) == [
        (0x1000, "__sin_fma", 3), (0x1004, "__sin_fma", 2), (0x1004, "__sin_fma", 1),
        (0x7F0000000000, "0x7f0000000000", 10), (0x7F0000000010, "0x7f0000000000", 4),
        (0x7F0000000015, "0x7f0000000000", 6),
        (0x1010, "__sin_fma", 8), (0x1004, "__sin_fma", 1)]


CALLGRIND_CACHE = """# callgrind format
version: 1
positions: instr
events: Ir Dr Dw I1mr D1mr D1mw ILmr DLmr DLmw
fn=(1) 0x7f0000000000
0x7f0000000000 5 1 0 0 1 0 0 1
+4 3 2
+4 2 1 0 0 1 0 0 0 0
calls=1 0x1000
+3 90 9 0 0 4 0 0 3
* 4 1 1 0 1 1 0 1 1
"""


def test_callgrind_costs_read_the_named_event_and_trailing_zeros():
    # DLmr is the eighth column: 1 at 0x...00; the line at +4 stops after Dr (DLmr 0); +8
    # has an explicit 0; the call's inclusive 3 is not the site's; then 1 at 0x...0b
    assert callgrind_costs(CALLGRIND_CACHE, "DLmr") == [
        (0x7F0000000000, "0x7f0000000000", 1), (0x7F000000000B, "0x7f0000000000", 1)]
    assert [c for _, _, c in callgrind_costs(CALLGRIND_CACHE, "Dr")] == [1, 2, 1, 1]



def probe_output(tmp_path, source: str, patched: bool) -> str:
    """The last word a probe script prints, run in a fresh process with numba's debug
    mode on and, if ``patched``, the profiler's ``ordinary_build`` applied first."""
    root = str(Path(__file__).resolve().parents[2])
    head = f"import sys\nsys.path.insert(0, {root!r})\n"
    if patched:
        head += "from benchmarks.profile_lines import ordinary_build\nordinary_build()\n"
    script = tmp_path / f"probe_{patched}.py"
    script.write_text(head + source)
    env = dict(os.environ, NUMBA_DEBUGINFO="1", NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("NUMBA_DISABLE_JIT", None)
    out = subprocess.run([sys.executable, str(script)], env=env, capture_output=True,
                         text=True, check=True).stdout
    return out.split()[-1]


BUILD_PROBE = """
from numba import njit

@njit
def helper(x):
    return x * 3.0 + 1.0

@njit
def caller(x):
    return helper(x) - helper(x + 1.0)

caller(1.0)
asm = next(iter(caller.inspect_asm().values()))
body = asm.split("6callerB", 1)[1].split(".size", 1)[0]   # caller's own code
print(sum(line.lstrip().startswith("call") for line in body.splitlines()))
"""


def test_the_profiled_build_inlines_as_the_ordinary_one_and_numba_debug_mode_does_not(tmp_path):
    """With NUMBA_DEBUGINFO numba marks every function noinline, so a profile of its build
    would count calls that ordinary code never makes; ``ordinary_build`` undoes that."""
    assert probe_output(tmp_path, BUILD_PROBE, False) == "2"   # debug build: two calls
    assert probe_output(tmp_path, BUILD_PROBE, True) == "0"    # inlined, as without debug


FILE_PROBE = """
from numba import njit
from swarm.kernels.grid import cell_range
from swarm.kernels.inlining import inlined

box = inlined(cell_range)   # inlined by numba itself, into caller's IR

@njit
def caller(x):
    return box(x, x, 0.5, (1.0, 2.0), 10, 10)

caller(1.0)
ir = next(iter(caller.inspect_llvm().values()))
print(any("DIFile" in line and '"grid.py"' in line for line in ir.splitlines()))
"""


def test_the_lines_of_a_kernel_numba_inlines_itself_keep_their_own_file(tmp_path):
    """Numba gives the lines of an ``inline='always'`` callee the caller's file; the
    profiled build files them under the callee's (grid.py here)."""
    assert probe_output(tmp_path, FILE_PROBE, False) == "False"
    assert probe_output(tmp_path, FILE_PROBE, True) == "True"
