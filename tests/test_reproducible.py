"""The numeric kernels are pinned before numpy loads (pipeline.core.reproducible): the same
bytes on every x86-64 host with AVX2, whatever its AVX-512 support."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline.core.reproducible import (NUMPY_DISABLED_TARGETS, OPENBLAS_CORE, _has_avx2,
                                pin_numeric_kernels)

REPO = Path(__file__).resolve().parents[1]
VARS = ("NPY_DISABLE_CPU_FEATURES", "OPENBLAS_CORETYPE")
PINNED_HOST = _has_avx2() and os.uname().machine in ("x86_64", "amd64")


def _python(code: str, **env) -> subprocess.CompletedProcess:
    clean = {k: v for k, v in os.environ.items() if k not in VARS}
    return subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                          text=True, env={**clean, **env}, timeout=120)


PROBE = """
import json, os
{first}
from numpy._core._multiarray_umath import __cpu_features__ as f
print(json.dumps({{"env": {{k: os.environ.get(k) for k in {vars!r}}},
                  "targets": {{k: bool(f.get(k)) for k in {targets!r}}}}}))
"""


def _probe(first: str, **env) -> tuple[dict, str]:
    r = _python(PROBE.format(first=first, vars=VARS,
                             targets=tuple(NUMPY_DISABLED_TARGETS.split())), **env)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), r.stderr


@pytest.mark.parametrize("first", ["import pipeline", "import parts",
                                   "from pipeline.design.build import compute"])
def test_importing_the_project_pins_the_kernels_numpy_then_uses(first):
    """Whichever way the project is entered, numpy loads with its AVX-512 targets off and
    OpenBLAS with the Haswell kernels (on any other host: nothing is set)."""
    got, err = _probe(first)
    if PINNED_HOST:
        assert got["env"] == {"NPY_DISABLE_CPU_FEATURES": NUMPY_DISABLED_TARGETS,
                              "OPENBLAS_CORETYPE": OPENBLAS_CORE}
        assert not any(got["targets"].values()), got["targets"]
    else:
        assert got["env"] == {k: None for k in VARS}
    assert "RuntimeWarning" not in err


def test_a_value_in_the_environment_is_kept():
    got, _ = _probe("import pipeline", OPENBLAS_CORETYPE="Sandybridge")
    assert got["env"]["OPENBLAS_CORETYPE"] == "Sandybridge"


@pytest.mark.skipif(not PINNED_HOST, reason="nothing is pinned on a host without AVX2")
def test_numpy_loaded_first_is_named_in_a_warning():
    """Too late to pin: the kernels are the host's own, and a warning says so."""
    r = _python("import numpy, pipeline")
    assert r.returncode == 0, r.stderr
    assert "RuntimeWarning" in r.stderr and "numpy was imported before" in r.stderr


def test_pinning_again_sets_nothing_new():
    """In this process the project was imported first (conftest): already pinned."""
    if PINNED_HOST:
        assert all(os.environ.get(k) for k in VARS)
    assert pin_numeric_kernels() == {}


DIGEST = """
import hashlib, json
from dataclasses import asdict
from pathlib import Path
from pipeline.design.build import compute
from pipeline.sim3d import urdf
d = compute(Path("bom"), None, 2, progress=False)   # every part built, no cache
h = hashlib.sha256(json.dumps(asdict(d.walker), sort_keys=True).encode())
for name, data in sorted(urdf.urdf_files(d, None).items()):
    h.update(name.encode()); h.update(data if isinstance(data, bytes) else data.encode())
print(h.hexdigest())
"""


@pytest.mark.slow
@pytest.mark.skipif(not PINNED_HOST, reason="the kernels compared need AVX2")
def test_the_design_does_not_depend_on_the_kernels_left_to_the_host():
    """What the pin leaves to the host (numpy's AVX2 targets against its SSE4 baseline;
    OpenBLAS's Haswell kernels against Sandybridge's) does not move a bit of the planar
    walker or of the URDF, every part built and measured anew under each."""
    digests = set()
    for env in ({}, {"NPY_DISABLE_CPU_FEATURES": f"X86_V3 {NUMPY_DISABLED_TARGETS}",
                     "OPENBLAS_CORETYPE": "Sandybridge"}):
        r = _python(DIGEST, **env)
        assert r.returncode == 0, r.stderr
        digests.add(r.stdout.strip())
    assert len(digests) == 1, digests
