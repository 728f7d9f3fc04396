"""The same bytes on every x86-64 host: the numeric kernels pinned before numpy loads.

numpy and its OpenBLAS pick their kernels by the host's CPU when they load. Two of those
choices change results in the last bit, and a last bit is enough to change an output
file (the URDF's inertias, printed with ``repr``) and every digest-keyed result behind
the design (its maps, its probability of walking, its disturbance figures):

- numpy's float64 ``sin``, ``cos``, ``exp``, ``log``... run Intel SVML on an AVX-512 host
  and the C library elsewhere (the two differ by an ulp here and there); the part
  generators' circles and the mass properties of the meshes they make go through them;
- OpenBLAS's AVX-512 kernels (SkylakeX and later, Zen 4) sum small products in another
  order than its AVX2 (Haswell) ones.

:func:`pin_numeric_kernels` makes every host with AVX2 run numpy without its AVX-512
dispatch targets and OpenBLAS with its Haswell kernels, through the environment variables
the two libraries read when they load (``NPY_DISABLE_CPU_FEATURES``,
``OPENBLAS_CORETYPE``), so it must run before numpy is first imported: ``import pipeline``
runs it (and ``import parts``, through it). A value already in the environment is kept (to
compare kernels deliberately). Worker processes inherit the environment.
"""

from __future__ import annotations

import os
import platform
import sys
import warnings

# numpy 2's dispatch targets above x86-64-v3 (AVX2, FMA3): its AVX-512 ones
NUMPY_DISABLED_TARGETS = "X86_V4 AVX512_ICL AVX512_SPR"
# OpenBLAS's kernels for x86-64-v3: every host with AVX2 can run them
OPENBLAS_CORE = "Haswell"


def _has_avx2() -> bool:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    return "avx2" in line.split()
    except OSError:
        pass
    return False


def pin_numeric_kernels() -> dict[str, str]:
    """Set ``NPY_DISABLE_CPU_FEATURES`` and ``OPENBLAS_CORETYPE`` (module docstring) unless
    already set, on an x86-64 Linux host with AVX2; the variables set (none elsewhere).
    Without effect on a numpy already loaded: a warning then says so."""
    if platform.machine().lower() not in ("x86_64", "amd64") or not _has_avx2():
        return {}
    wanted = {"NPY_DISABLE_CPU_FEATURES": NUMPY_DISABLED_TARGETS,
              "OPENBLAS_CORETYPE": OPENBLAS_CORE}
    added = {k: v for k, v in wanted.items() if k not in os.environ}
    if added and "numpy" in sys.modules:
        warnings.warn("numpy was imported before parts/pipeline: its kernels are the host's "
                      "own, and results may differ in the last bit from another host's "
                      "(import pipeline first)", RuntimeWarning, stacklevel=3)
    os.environ.update(added)
    return added
