"""pipeline.core.numbers: rounding to significant digits, and its −0, NaN and inf cases."""

from __future__ import annotations

import math
import random

import pytest

from pipeline.core.numbers import round_floats, round_sig, round_sig_or_none


def test_rounds_to_significant_digits():
    assert round_sig(0.1 + 0.2) == 0.3                      # 9 digits by default
    assert round_sig(1 / 3, 4) == 0.3333
    assert round_sig(-123456.789, 3) == -123000.0
    assert round_sig(6.02214076e23, 2) == 6.0e23
    assert round_sig(1.25e-7, 2) == 1.2e-7                 # the binary value is below 1.25e-7
    assert round_sig(2, 9) == 2.0 and isinstance(round_sig(2, 9), float)


def test_agrees_with_scientific_formatting():
    rng = random.Random(7)
    for _ in range(2000):
        x = rng.uniform(-1, 1) * 10.0 ** rng.randint(-30, 30)
        for digits in (1, 4, 9, 10, 17):
            assert round_sig(x, digits) == float(f"{x:.{digits - 1}e}"), (x, digits)


@pytest.mark.parametrize("zero", [0.0, -0.0, 0])
def test_zero_loses_its_sign(zero):
    out = round_sig(zero)
    assert out == 0.0 and math.copysign(1.0, out) == 1.0
    assert math.copysign(1.0, round_floats({"a": [zero * 1.0]})["a"][0]) == 1.0


def test_nan_and_inf():
    assert math.isnan(round_sig(math.nan))
    assert round_sig(math.inf) == math.inf and round_sig(-math.inf) == -math.inf
    for x in (None, math.nan, math.inf, -math.inf):
        assert round_sig_or_none(x) is None
    assert round_sig_or_none(2 / 3, 3) == 0.667


def test_round_floats_walks_documents():
    doc = {"a": (1 / 3, [2 / 3, {"b": math.nan}]), "n": 3, "t": True, "s": "x", "z": None}
    assert round_floats(doc, 3) == {"a": [0.333, [0.667, {"b": None}]], "n": 3, "t": True,
                                    "s": "x", "z": None}
    assert round_floats(-math.inf) is None
