"""Bad FEA input raises PdwError subclasses with a clear message."""

import json

import manifold3d
import numpy as np
import pytest
import trimesh

from pipeline.cli import main
from pipeline.core.errors import GeometryError, PdwError, ValidationError
from pipeline.strength import fea

pytestmark = pytest.mark.fea

MAT = fea.ElasticMaterial(2e9, 0.3)


def case(fixed="x=min", loaded="x=max"):
    return fea.LoadCase(fea.PlaneSelector.parse(fixed), fea.PlaneSelector.parse(loaded), (0, 0, -1.0))


def test_empty_mesh():
    with pytest.raises(GeometryError, match="empty"):
        fea.analyse(trimesh.Trimesh(), MAT, case())


def test_non_watertight_mesh():
    box = trimesh.creation.box(extents=(10, 10, 10))
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-1])
    with pytest.raises(GeometryError, match="not watertight"):
        fea.analyse(open_box, MAT, case())


def test_empty_manifold():
    with pytest.raises(GeometryError, match="empty"):
        fea.analyse(manifold3d.Manifold(), MAT, case())


def test_no_facets_on_fixed_region():
    # a ball far from the part selects nothing
    c = fea.LoadCase(fea.BallSelector((500.0, 0, 0), 1.0), fea.PlaneSelector.parse("x=max"), (0, 0, 1.0))
    with pytest.raises(GeometryError, match="no boundary facets on the fixed set"):
        fea.analyse(trimesh.creation.box(extents=(10, 10, 10)), MAT, c)


def test_no_facets_on_plane_of_a_sphere():
    # a sphere has no flat facet at x = min: every facet touches the plane in at most a vertex
    s = trimesh.creation.icosphere(subdivisions=1, radius=5.0)
    with pytest.raises(GeometryError, match="no boundary facets on the fixed set x=min"):
        fea.analyse(s, MAT, case(), fea.MeshOptions(20.0))


def test_loaded_equals_fixed():
    with pytest.raises(GeometryError, match="all fixed"):
        fea.analyse(trimesh.creation.box(extents=(10, 10, 10)), MAT, case("z=max", "z=max"))


@pytest.mark.parametrize("text", ["x", "w=min", "x=middle", "x=min=max"])
def test_bad_plane_text(text):
    with pytest.raises(ValidationError, match="AXIS=min"):
        fea.PlaneSelector.parse(text)


@pytest.mark.parametrize("e, nu", [(0.0, 0.3), (-1.0, 0.3), (2e9, 0.5), (2e9, float("nan"))])
def test_bad_material(e, nu):
    with pytest.raises(ValidationError, match="not allowed"):
        fea.ElasticMaterial(e, nu)


def test_bad_force_and_options():
    with pytest.raises(ValidationError, match="force"):
        fea.LoadCase(fea.PlaneSelector.parse("x=min"), fea.PlaneSelector.parse("x=max"), (1.0, np.inf, 0))
    with pytest.raises(ValidationError, match="zero: it has no direction"):
        fea.LoadCase(fea.PlaneSelector.parse("x=min"), fea.PlaneSelector.parse("x=max"), (0, 0, 0))
    with pytest.raises(ValidationError, match="max volume"):
        fea.MeshOptions(max_volume_mm3=0.0)
    assert issubclass(fea.FeaError, PdwError)


def test_cli_fea_axial_bar_and_errors(tmp_path, capsys):
    box = trimesh.creation.box(extents=(100.0, 10.0, 10.0))
    stl = tmp_path / "bar.stl"
    box.export(stl)
    base = ["fea", str(stl), "--fix-plane", "x=min", "--load-plane", "x=max", "--no-cache"]
    rc = main(base + ["--youngs-modulus-mpa", "2000", "--poisson", "0.3", "--force", "100", "0", "0",
                      "--max-volume-mm3", "40", "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["p99_von_mises_mpa"] == pytest.approx(1.0, rel=0.05)  # F / A = 100 N / 100 mm²
    assert out["max_displacement_mm"] == pytest.approx(0.05, rel=0.05)  # F L / (E A)
    assert out["n_elements"] > 0
    # an STL with no triangles, and a modulus without a Poisson ratio, exit 2 with a message
    junk = tmp_path / "junk.stl"
    junk.write_text("solid nothing\nendsolid nothing\n")
    assert main(["fea", str(junk), "--fix-plane", "x=min", "--load-plane", "x=max",
                 "--youngs-modulus-mpa", "2000", "--poisson", "0.3", "--force", "0", "0", "1"]) == 2
    assert "error:" in capsys.readouterr().err
    assert main(base + ["--youngs-modulus-mpa", "2000", "--force", "0", "0", "1"]) == 2
    assert "--poisson" in capsys.readouterr().err
