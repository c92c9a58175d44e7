"""profile_lines' bookkeeping: numba's symbol names and samples placed in loaded functions."""

from benchmarks.profile_lines import locate, numba_name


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
    samples = [(100, "?"), (199, "?"), (200, "libm"), (320, "?"), (50, "python"), (320, "?")]
    in_code, elsewhere = locate(samples, ranges)
    assert in_code == {(0, 16): 1, (0, 115): 1, (1, 20): 2}   # 199 - 100 + 16 = 115
    assert elsewhere == {"libm": 1, "python": 1}              # 200 is past f's last byte
