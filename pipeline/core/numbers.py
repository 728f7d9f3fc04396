"""Rounding floats to significant digits for deterministic output files.

Every float written to ``generated/`` goes through :func:`round_sig` (or
:func:`round_floats` for a whole document), so a file does not change with last-bit noise.
The behaviour at the edges is fixed here, once:

- zero: ``0.0`` and ``-0.0`` both give ``0.0`` (the sign of zero is noise; no ``-0.0`` is
  ever written);
- NaN, +inf, -inf: :func:`round_sig` returns them unchanged (it is a numeric function);
  :func:`round_sig_or_none` and :func:`round_floats` give ``None`` for them (JSON and our
  YAML have no NaN or infinity: a missing number is ``null``);
- other values: the nearest float to the decimal rounded to ``digits`` significant digits
  (``float(f"{x:.{digits}g}")``, round-half-even on the exact binary value).
"""

from __future__ import annotations

import math
from typing import Any

DIGITS = 9  # significant digits of the generated files, unless a writer says otherwise


def round_sig(x: float, digits: int = DIGITS) -> float:
    """``x`` rounded to ``digits`` (>= 1) significant digits, as a float.

    ``±0.0`` gives ``0.0``; NaN and ±inf are returned unchanged (see the module docstring).
    """
    x = float(x)
    if x == 0.0:
        return 0.0
    if not math.isfinite(x):
        return x
    return float(f"{x:.{digits}g}")


def round_sig_or_none(x: float | None, digits: int = DIGITS) -> float | None:
    """:func:`round_sig` of a finite ``x``; ``None`` for None, NaN and ±inf."""
    if x is None or not math.isfinite(float(x)):
        return None
    return round_sig(x, digits)


def round_floats(obj: Any, digits: int = DIGITS) -> Any:
    """``obj`` with every float (also inside dicts, lists and tuples) passed through
    :func:`round_sig_or_none`; tuples become lists, other values are kept as they are
    (ints and bools included)."""
    if isinstance(obj, float):
        return round_sig_or_none(obj, digits)
    if isinstance(obj, dict):
        return {k: round_floats(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [round_floats(v, digits) for v in obj]
    return obj


__all__ = ["DIGITS", "round_floats", "round_sig", "round_sig_or_none"]
