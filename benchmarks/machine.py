"""The machine a benchmark ran on, recorded beside its numbers.

``cpu_model`` is what the kernel calls the CPU ("AMD EPYC" on this VM, whatever its
generation); ``cpu_target`` is the CPU numba compiles for (LLVM's name, ``znver2``,
``znver5``): two runs compare only on the same target.
"""

from __future__ import annotations

import os
import platform
from typing import Any


def machine() -> dict[str, Any]:
    import llvmlite.binding
    import numba
    import numpy

    info: dict[str, Any] = {"python": platform.python_version(), "platform": platform.platform(),
                            "cpus": os.cpu_count(), "numpy": numpy.__version__,
                            "numba": numba.__version__,
                            "cpu_model": platform.processor(),
                            "cpu_target": os.environ.get("NUMBA_CPU_NAME")
                            or llvmlite.binding.get_host_cpu_name()}
    try:
        with open("/proc/cpuinfo") as fh:
            info["cpu_model"] = next(line.split(":", 1)[1].strip() for line in fh
                                     if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    try:
        with open("/proc/meminfo") as fh:
            info["mem_total_kb"] = int(fh.readline().split()[1])
    except (OSError, ValueError, IndexError):
        pass
    try:
        info["load_average"] = list(os.getloadavg())
    except OSError:
        pass
    return info
