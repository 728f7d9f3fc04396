"""The maps' cache is keyed on behaviour versions, not source digests
(``pipeline.dynamics.kneed.ENGINE_VERSION``, ``pipeline.dynamics.simplest.ENGINE_VERSION``,
``pipeline.stability.maps.MAPS_VERSION``): these tests fail when the behaviour they stand for
changes without a bump, so that an edit which keeps behaviour keeps the committed maps and
one that changes it cannot reuse them. Fingerprint and tolerances:
``tests/engine_fingerprint.py``."""

import json

import pytest

import engine_fingerprint as F
from conftest import BOM
from pipeline.design.build import compute
from pipeline.dynamics import kneed
from pipeline.model import thesis_nominal
from pipeline.stability import maps

BUMP = ("behaviour changed without a version bump: bump {what} (this invalidates the "
        "committed maps: recompute them, README 'Maps'), then rewrite the fingerprint: "
        ".venv/bin/python tests/engine_fingerprint.py --write\n")


@pytest.fixture(scope="module")
def golden():
    return json.loads(F.GOLDEN.read_text())


def _rewrite_hint(golden, key):
    now = F.versions()[key]
    if golden["versions"][key] != now:
        pytest.fail(f"{key} version is {now} but the fingerprint was written for "
                    f"{golden['versions'][key]}: rewrite it with "
                    f".venv/bin/python tests/engine_fingerprint.py --write")


@pytest.mark.slow
def test_kneed_engine_behaviour_matches_its_version(golden):
    _rewrite_hint(golden, "kneed_engine")
    inputs = {k: v["x0"] for k, v in golden["kneed"].items()}
    diff = F.compare_kneed(golden["kneed"], F.kneed_steps(inputs))
    assert not diff, BUMP.format(what="ENGINE_VERSION in pipeline/dynamics/kneed.py") + \
        "\n".join(diff)


def test_simplest_engine_behaviour_matches_its_version(golden):
    _rewrite_hint(golden, "simplest_engine")
    diff = F.compare_simplest(golden["simplest"], F.simplest_step())
    assert not diff, BUMP.format(what="ENGINE_VERSION in pipeline/dynamics/simplest.py") + \
        "\n".join(diff)


def test_map_classification_matches_its_version(golden):
    _rewrite_hint(golden, "maps")
    _rewrite_hint(golden, "kneed_engine")
    diff = F.compare_map_column(golden["map_column"], F.map_column())
    assert not diff, BUMP.format(what="MAPS_VERSION in pipeline/stability/maps/__init__.py") + \
        "\n".join(diff)


@pytest.mark.slow
def test_guard_sees_a_change_of_the_error_control(golden):
    """Equal error weights in the stiff phase (``stop_rate_tol_factor`` 1) change no
    outcome and move the end states only by about 1e-8, but the RK step counts by
    +20 … +80 %."""
    inputs = {k: v["x0"] for k, v in golden["kneed"].items()}
    cur = F.kneed_steps(inputs, {"stop_rate_tol_factor": 1.0})
    diff = F.compare_kneed(golden["kneed"], cur)
    assert any("integrator_steps" in d for d in diff)


@pytest.mark.slow
def test_guard_sees_a_looser_tolerance(golden):
    inputs = {k: v["x0"] for k, v in golden["kneed"].items()}
    assert F.compare_kneed(golden["kneed"], F.kneed_steps(inputs, {"rtol": 1e-8}))


@pytest.mark.slow
def test_guard_tolerates_last_bit_noise(golden):
    """A 1e-15 relative change of every start state (as another CPU's rounding would make)
    is not a behaviour change."""
    inputs = {k: [v * (1 + 1e-15) for v in g["x0"]] for k, g in golden["kneed"].items()}
    assert F.compare_kneed(golden["kneed"], F.kneed_steps(inputs)) == []


def test_map_key_follows_the_versions_not_the_source(monkeypatch):
    spec = maps.KneedSpec(thesis_nominal())
    opts = maps.MapOptions()
    req = _request(spec, opts)
    k0 = maps.map_key(spec, req, opts)
    monkeypatch.setattr(kneed, "ENGINE_VERSION", kneed.ENGINE_VERSION + 1)
    k1 = maps.map_key(spec, req, opts)
    monkeypatch.setattr(maps, "MAPS_VERSION", maps.MAPS_VERSION + 1)
    k2 = maps.map_key(spec, req, opts)
    assert len({k0, k1, k2}) == 3


def _request(spec, opts):
    targets = compute(BOM, progress=False).bom.targets
    return maps.requests_from_targets(spec, targets, opts, ["k"])[0]
