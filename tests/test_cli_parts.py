"""`pdw inertia`, `pdw parts --check-stale` and `pdw massprops` through the CLI."""

import json
import struct
from pathlib import Path

import numpy as np
import pytest

from pipeline.cli import main


def write_binary_stl(path, vertices, faces):
    """Plain binary STL writer (independent of the pipeline's)."""
    tri = np.asarray(vertices, float)[np.asarray(faces)]
    out = bytearray(b"\0" * 80 + struct.pack("<I", len(tri)))
    for t in tri:
        n = np.cross(t[1] - t[0], t[2] - t[0])
        n = n / np.linalg.norm(n)
        out += struct.pack("<12fH", *n, *t.ravel(), 0)
    path.write_bytes(bytes(out))


def cube_mesh(a, b, c, offset):
    v = np.array([[x, y, z] for x in (0, a) for y in (0, b) for z in (0, c)], float) + offset
    # outward-oriented triangles of the box with vertices indexed by (x, y, z) bits
    f = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    return v, f


def test_inertia_of_cube_stl_matches_closed_form(tmp_path, capsys):
    a, b, c = 20.0, 30.0, 40.0  # mm
    v, f = cube_mesh(a, b, c, [5.0, 0.0, -10.0])
    path = tmp_path / "box.stl"
    write_binary_stl(path, v, f)
    rho = 1240.0
    assert main(["inertia", str(path), "--density", str(rho), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    m = rho * a * b * c * 1e-9
    assert out["mass"]["value"] == pytest.approx(m, rel=1e-6)
    np.testing.assert_allclose(out["com"]["value"], [0.015, 0.015, 0.010], rtol=1e-6)
    A, B, C = a * 1e-3, b * 1e-3, c * 1e-3
    want = np.diag([B * B + C * C, A * A + C * C, A * A + B * B]) * m / 12
    np.testing.assert_allclose(out["inertia_about_com"]["value"], want, rtol=1e-6, atol=1e-15)
    # the text form runs too and reports the same mass
    assert main(["inertia", str(path), "--density", str(rho)]) == 0
    assert f"{m:.6g} kg" in capsys.readouterr().out


def test_inertia_rejects_open_mesh_and_bad_density(tmp_path, capsys):
    v, f = cube_mesh(10.0, 10.0, 10.0, 0.0)
    path = tmp_path / "open.stl"
    write_binary_stl(path, v, f[:-1])  # one triangle missing
    assert main(["inertia", str(path), "--density", "1000"]) == 2
    assert "not closed" in capsys.readouterr().err
    write_binary_stl(path, v, f)
    assert main(["inertia", str(path), "--density", "-5"]) == 2
    assert main(["inertia", str(tmp_path / "nope.stl"), "--density", "1000"]) == 2


def test_parts_bad_bom_exit_2_and_check_stale_exit_1(tmp_path, capsys):
    bom = tmp_path / "bom"
    bom.mkdir()
    (bom / "materials.yaml").write_text("materials: [unclosed\n")
    out = tmp_path / "gen"
    assert main(["parts", "--bom", str(bom), "--out", str(out)]) == 2
    assert not out.exists()
    assert "nothing was written" in capsys.readouterr().err


@pytest.fixture
def cache_env(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("PDW_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "pdw-cache"))


@pytest.mark.slow
def test_parts_then_check_stale_then_massprops(tmp_path, capsys, cache_env):
    bom = Path(__file__).resolve().parents[1] / "bom"
    out = tmp_path / "gen"
    assert main(["parts", "--no-check", "--bom", str(bom), "--out", str(out)]) == 0
    assert "file(s) written" in capsys.readouterr().out
    assert main(["parts", "--bom", str(bom), "--out", str(out), "--check-stale"]) == 0
    capsys.readouterr()
    (out / "massprops.json").write_text("{}\n")
    assert main(["parts", "--bom", str(bom), "--out", str(out), "--check-stale"]) == 1
    err = capsys.readouterr().err
    assert "massprops.json (differs)" in err and "1 file(s)" in err
    # massprops --json prints what `pdw parts` writes, and notes the stale file
    assert main(["massprops", "--bom", str(bom), "--out", str(out), "--json"]) == 0
    cap = capsys.readouterr()
    doc = json.loads(cap.out)
    assert set(doc["segments"]) == {"hip", "outer_thigh", "outer_shank", "inner_thigh",
                                    "inner_shank"}
    assert "stale" in cap.err
    assert main(["parts", "--no-check", "--bom", str(bom), "--out", str(out)]) == 0
    assert "built 0 part(s)" in capsys.readouterr().out
    assert main(["massprops", "--bom", str(bom), "--out", str(out), "--json"]) == 0
    cap = capsys.readouterr()
    assert cap.out == (out / "massprops.json").read_text() and "stale" not in cap.err
    assert main(["massprops", "--bom", str(bom), "--out", str(out)]) == 0
    table = capsys.readouterr().out
    assert "outer_shank" in table and "robot total" in table
