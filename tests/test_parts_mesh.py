"""parts.mesh: deterministic binary STL and trimesh round trip."""

import hashlib
import io
import struct
import subprocess
import sys

import pytest
import trimesh

from parts.mesh import STL_HEADER, stl_bytes, to_trimesh
from parts.registry import GENERATORS, build_part


@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_stl_bytes_identical_between_builds(name):
    a = stl_bytes(build_part(name))
    b = stl_bytes(build_part(name))
    assert a == b
    assert a[:80] == STL_HEADER
    n = struct.unpack("<I", a[80:84])[0]
    assert len(a) == 84 + 50 * n and n > 0


@pytest.mark.parametrize("name", ["foot", "hip_joint_thigh", "spacer"])
def test_stl_round_trip_keeps_volume(name):
    m = build_part(name)
    back = trimesh.load(io.BytesIO(stl_bytes(m)), file_type="stl")
    assert back.is_watertight
    assert back.volume == pytest.approx(m.volume(), rel=1e-5)  # float32 vertices
    assert to_trimesh(m).volume == pytest.approx(m.volume(), rel=1e-9)


def test_stl_bytes_identical_across_processes():
    code = ("import hashlib,sys; from parts.mesh import stl_bytes; from parts.registry import build_part;"
            "sys.stdout.write(hashlib.sha256(stl_bytes(build_part('knee_joint_thigh'))).hexdigest())")
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
            for _ in range(2)]
    here = hashlib.sha256(stl_bytes(build_part("knee_joint_thigh"))).hexdigest()
    assert runs[0] == runs[1] == here
