"""Checks of YAML input values, each problem reported as ``<file>:<line>: <key path>: ...``.

The one validator of the input files (``bom/*.yaml``, ``bom/loads.yaml``) and of parameter
names given on the command line. It works on a :class:`pipeline.core.yamlsrc.YamlSource`
(which keeps the line of every key and value) and records problems there; nothing is
raised, so every problem of a file is reported at once.

- :class:`Validator` checks a value at an explicit key path (``number``, ``integer``,
  ``text``, ``boolean``, ``enum``, ``vector``, ``unit_vector``, ``mapping``);
- :class:`YamlMap` is one mapping of a file with its allowed keys: unknown keys are reported
  when it is made (with a "did you mean" for a typo or a wrong unit suffix), and its typed
  getters read a key through the :class:`Validator`;
- :func:`unknown_name` and :func:`did_you_mean` phrase an unknown name (a part, a
  parameter) with its closest allowed one;
- :func:`name_problem` checks a user-chosen name (a part, a material, a load case) against
  :data:`NAME_PATTERN`: such names become file names (``stl/<part>.stl``) and keys of
  output documents, so they are plain ASCII words, never a path.

Every number whose key ends in a unit suffix (``mass_g``, ``length_mm``) is also checked
against that unit's plausibility bound (:func:`pipeline.core.bounds.unit_bound`), in
:meth:`Validator.number` and :meth:`Validator.vector`.

A getter returns ``None`` for a bad value, after recording the problem.
"""

from __future__ import annotations

import difflib
import enum
import math
import re
from typing import Any, Iterable

import numpy as np

from pipeline.core.bounds import check_unit_value
from pipeline.core.yamlsrc import YamlSource

# Closest-name threshold of difflib's ratio: a typo of one or two characters in a name of
# six or more, not an unrelated name.
MATCH_CUTOFF = 0.6

UNIT_SUFFIXES = {
    "mm": "millimetres", "m": "metres", "cm": "centimetres", "um": "micrometres",
    "g": "grams", "kg": "kilograms", "mg": "milligrams",
    "mpa": "MPa", "gpa": "GPa", "pa": "Pa", "kpa": "kPa",
    "deg": "degrees", "rad": "radians", "kg_m3": "kg/m³", "g_cm3": "g/cm³",
    "nm_per_rad": "N·m/rad", "nms_per_rad": "N·m·s/rad", "n": "newtons",
}
_SUFFIX_ORDER = sorted(UNIT_SUFFIXES, key=len, reverse=True)  # "kg_m3" before "m3"

# A user-chosen name: ASCII letters, digits, "_" and "-", starting with a letter or digit,
# at most NAME_MAX_CHARS long. It becomes a file name and a key, so "..", "/", spaces and
# look-alike unicode letters are refused where the name is read.
NAME_MAX_CHARS = 64
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,%d}" % (NAME_MAX_CHARS - 1), re.ASCII)
NAME_RULE = (f"a name is 1 to {NAME_MAX_CHARS} ASCII letters, digits, '_' or '-', "
             "starting with a letter or digit")


# --------------------------------------------------------------------------- phrasing
def split_unit(key: str) -> tuple[str, str | None]:
    """``"mass_g"`` → ``("mass", "g")``; ``(key, None)`` without a known unit suffix."""
    for suf in _SUFFIX_ORDER:
        if key.endswith("_" + suf) and len(key) > len(suf) + 1:
            return key[: -len(suf) - 1], suf
    return key, None


def describe(value: Any) -> str:
    """A value as a message shows it: ``'heavy' (str)``, ``a mapping``, ``a list of 3``."""
    if value is None:
        return "null (empty)"
    if isinstance(value, bool):
        return f"{value!r} (true/false)"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({type(value).__name__})"


def is_number(value: Any) -> bool:
    """An int or float (not a bool)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def close_match(name: Any, known: Iterable[Any]) -> str | None:
    """The allowed name closest to ``name`` (one differing only in case first; None if
    none is close)."""
    known = sorted(map(str, known))
    same = [k for k in known if k.casefold() == str(name).casefold()]
    if same:
        return same[0]
    close = difflib.get_close_matches(str(name), known, n=1, cutoff=MATCH_CUTOFF)
    return close[0] if close else None


def did_you_mean(name: Any, known: Iterable[Any]) -> str:
    """``"; did you mean 'x'?"`` for the closest known name, or ``""``."""
    close = close_match(name, known)
    return f"; did you mean {close!r}?" if close else ""


def unknown_name(what: str, name: Any, known: Iterable[Any]) -> str:
    """``"unknown <what> 'x' (did you mean 'y'? allowed: a, b)"`` (``known`` in its order)."""
    known = [str(k) for k in known]
    close = close_match(name, known)
    hint = f"did you mean {close!r}? " if close else ""
    return f"unknown {what} {name!r} ({hint}allowed: {', '.join(known)})"


def name_problem(name: Any) -> str | None:
    """Why ``name`` is not a valid user-chosen name (:data:`NAME_PATTERN`), or None."""
    if not isinstance(name, str):
        return f"the name {describe(name)} is not text ({NAME_RULE})"
    if NAME_PATTERN.fullmatch(name) is None:
        return f"the name {name!r} is not allowed ({NAME_RULE})"
    return None


def unit_key(path: tuple) -> str | None:
    """The last text key of ``path`` (the one whose suffix gives the value's unit)."""
    for p in reversed(tuple(path)):
        if isinstance(p, str):
            return p
    return None


def unknown_key(key: str, allowed: Iterable[str]) -> tuple[str, str | None]:
    """(message, suggested key) for a key that is not allowed in its mapping.

    The suggestion is the allowed key with the same stem and another unit suffix
    (``mass_g`` for ``mass_kg``), else the closest allowed key (a typo).
    """
    allowed = tuple(allowed)
    allowed_list = ", ".join(allowed)
    stem, unit = split_unit(key)
    for a in allowed:
        a_stem, a_unit = split_unit(a)
        if a_unit and unit and a_stem == stem and unit != a_unit:
            return (f"unknown key; wrong unit: this file gives {a_stem} in "
                    f"{UNIT_SUFFIXES[a_unit]} as {a!r} (allowed keys: {allowed_list})", a)
    close = close_match(key, allowed)
    if close:
        return f"unknown key; did you mean {close!r}? (allowed keys: {allowed_list})", close
    return f"unknown key (allowed keys: {allowed_list})", None


def _interval(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    """The allowed range as a phrase: ``"must be > 0"`` or ``"(0, 1]"``."""
    if lo is not None and hi is not None:
        return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    if lo is not None:
        return f"must be {'>' if lo_open else '>='} {lo:g}"
    return f"must be {'<' if hi_open else '<='} {hi:g}"


# --------------------------------------------------------------------------- values
class Validator:
    """Typed checks of values at key paths of one YAML file; problems go to ``src``."""

    def __init__(self, src: YamlSource):
        self.src = src

    def bad(self, path: tuple, message: str, *, value_line: bool = False) -> None:
        """Record ``message`` at ``path`` (the key's line, or the value's)."""
        self.src.problem(tuple(path), message, value_line=value_line)

    def reject(self, path: tuple, value: Any, requirement: str) -> None:
        """Record ``"<value> is not allowed (<requirement>)"`` at the value's line."""
        self.bad(path, f"{describe(value)} is not allowed ({requirement})", value_line=True)

    def unknown_keys(self, path: tuple, mapping: dict, allowed: Iterable[str]) -> set[str]:
        """Report every key of ``mapping`` not in ``allowed``; return the keys suggested."""
        allowed = tuple(allowed)
        suggested: set[str] = set()
        for key in mapping:
            if key not in allowed:
                message, suggestion = unknown_key(key, allowed)
                self.bad(tuple(path) + (key,), message)
                if suggestion:
                    suggested.add(suggestion)
        return suggested

    def mapping(self, path: tuple, value: Any, allowed: Iterable[str],
                what: str = "a mapping") -> dict | None:
        """``value`` if it is a mapping (its unknown keys reported), else None."""
        if not isinstance(value, dict):
            self.bad(path, f"expected {what}, found {describe(value)}", value_line=True)
            return None
        self.unknown_keys(path, value, allowed)
        return value

    def number(self, path: tuple, value: Any, lo: float | None = None, hi: float | None = None,
               *, lo_open: bool = False, hi_open: bool = False,
               nullable: bool = False) -> float | None:
        """A finite number in the interval from ``lo`` to ``hi`` (either may be None or
        infinite: no bound; ``*_open``: the bound itself is excluded)."""
        if value is None and nullable:
            return None
        if not is_number(value) or not math.isfinite(value):
            self.reject(path, value, "must be a finite number" + (" or null" if nullable else ""))
            return None
        lo = None if lo is None or lo == -math.inf else lo
        hi = None if hi is None or hi == math.inf else hi
        v = float(value)
        if ((lo is not None and (v <= lo if lo_open else v < lo))
                or (hi is not None and (v >= hi if hi_open else v > hi))):
            interval = _interval(lo, hi, lo_open, hi_open)
            if lo is not None and hi is not None:
                self.bad(path, f"{describe(value)} is outside {interval}", value_line=True)
            else:
                self.reject(path, value, interval)
            return None
        return self.plausible(path, v)

    def plausible(self, path: tuple, value: float) -> float | None:
        """``value`` if it lies inside the plausibility bound of its key's unit suffix
        (``path``'s last text key; :func:`pipeline.core.bounds.unit_bound`), else None
        after reporting. A key without a unit suffix is not bounded here."""
        key = unit_key(path)
        problem = None if key is None else check_unit_value(key, value)
        if problem is not None:
            self.bad(path, problem, value_line=True)
            return None
        return value

    def name(self, path: tuple, name: Any) -> bool:
        """True if ``name`` (the last key of ``path``) is a valid user-chosen name, else
        report it at the key's line."""
        problem = name_problem(name)
        if problem is not None:
            self.bad(path, problem)
        return problem is None

    def integer(self, path: tuple, value: Any, minimum: int = 0) -> int | None:
        """A whole number >= ``minimum`` (a float with an integral value is accepted)."""
        if isinstance(value, bool) or not isinstance(value, int):
            if is_number(value) and math.isfinite(value) and float(value).is_integer():
                value = int(value)
            else:
                self.reject(path, value, "must be a whole number")
                return None
        if value < minimum:
            self.reject(path, value, f"must be >= {minimum}")
            return None
        return value

    def text(self, path: tuple, value: Any, *, nonempty: bool = True,
             nullable: bool = False) -> str | None:
        if value is None and nullable:
            return None
        if not isinstance(value, str) or (nonempty and not value.strip()):
            self.reject(path, value, "must be non-empty text" + (" or null" if nullable else ""))
            return None
        return value

    def boolean(self, path: tuple, value: Any) -> bool | None:
        if not isinstance(value, bool):
            self.reject(path, value, "must be true or false")
            return None
        return value

    def enum(self, path: tuple, value: Any, cls: type[enum.Enum]):
        """The member of ``cls`` whose value is ``value``."""
        for e in cls:
            if isinstance(value, str) and e.value == value:
                return e
        choices = [e.value for e in cls]
        hint = did_you_mean(value, choices) if isinstance(value, str) else ""
        self.reject(path, value, "must be one of " + ", ".join(choices) + hint)
        return None

    def vector(self, path: tuple, value: Any, n: int = 3, *, positive: bool = False,
               nonzero: bool = False) -> tuple[float, ...] | None:
        """A list of ``n`` finite numbers (all > 0 if ``positive``, not all 0 if ``nonzero``)."""
        if (not isinstance(value, list) or len(value) != n
                or not all(is_number(x) and math.isfinite(x) for x in value)):
            self.reject(path, value, f"must be a list of {n} finite numbers")
            return None
        out = tuple(float(x) for x in value)
        if any(self.plausible(tuple(path) + (i,), x) is None for i, x in enumerate(out)):
            return None
        if positive and not all(x > 0 for x in out):
            self.reject(path, value, "every entry must be > 0")
            return None
        if nonzero and not any(x != 0 for x in out):
            self.reject(path, value, "must not be the zero vector")
            return None
        return out

    def unit_vector(self, path: tuple, value: Any) -> tuple[float, float, float] | None:
        """A non-zero 3-vector, normalised to length 1."""
        v = self.vector(path, value, 3, nonzero=True)
        if v is None:
            return None
        a = np.asarray(v, dtype=float)
        return tuple(float(x) for x in a / np.linalg.norm(a))


# --------------------------------------------------------------------------- mappings
class YamlMap:
    """One mapping of a YAML file at ``path``, with the keys it allows.

    Unknown keys are reported at once (unless ``free_keys``); a required key that is
    missing is reported by the getter, except when an unknown key was taken for a typo
    of it (then the typo's message says it all). ``ok`` is False (and ``d`` empty) when
    ``value`` is not a mapping.
    """

    def __init__(self, src: YamlSource, path: tuple, value: Any, allowed: Iterable[str],
                 what: str = "a mapping", free_keys: bool = False):
        self.src, self.path, self.allowed = src, tuple(path), tuple(allowed)
        self.check = Validator(src)
        self.ok = isinstance(value, dict)
        self.d: dict = value if self.ok else {}
        self.suggested: set[str] = set()
        if not self.ok:
            self.check.bad(self.path, f"expected {what}, found {describe(value)}",
                           value_line=True)
        elif not free_keys:
            self.suggested = self.check.unknown_keys(self.path, self.d, self.allowed)

    def has(self, key: str) -> bool:
        return key in self.d

    def sub(self, key: Any) -> tuple:
        """The key path of ``key`` in this mapping."""
        return self.path + (key,)

    def get(self, key: str, required: bool = True, default: Any = None) -> tuple[bool, Any]:
        """(present, value); a missing required key is reported (unless a typo was seen)."""
        if key in self.d:
            return True, self.d[key]
        if required and self.ok and key not in self.suggested:
            self.src.problem(self.path, f"missing key {key!r}")
        return False, default

    def reject(self, key: str, value: Any, requirement: str) -> None:
        """Record ``"<value> is not allowed (<requirement>)"`` at ``key``."""
        self.check.reject(self.sub(key), value, requirement)

    # typed getters: None (after reporting) when bad; ``default`` when absent and optional
    def number(self, key: str, *, required: bool = True, default: float | None = None,
               positive: bool = False, nonneg: bool = False, lo: float | None = None,
               hi: float | None = None, nullable: bool = False) -> float | None:
        """A finite number; ``positive``: > 0, ``nonneg``: >= 0, ``lo``/``hi``: bounds."""
        present, v = self.get(key, required, default)
        if not present:
            return default
        lo_open = positive and (lo is None or lo <= 0)
        if positive or nonneg:
            lo = 0.0 if lo is None else max(lo, 0.0)
        return self.check.number(self.sub(key), v, lo, hi, lo_open=lo_open, nullable=nullable)

    def integer(self, key: str, *, required: bool = True, default: int | None = None,
                minimum: int = 0) -> int | None:
        present, v = self.get(key, required, default)
        if not present:
            return default
        return self.check.integer(self.sub(key), v, minimum)

    def text(self, key: str, *, required: bool = True, default: str | None = None,
             nonempty: bool = True, nullable: bool = False) -> str | None:
        present, v = self.get(key, required, default)
        if not present:
            return default
        return self.check.text(self.sub(key), v, nonempty=nonempty, nullable=nullable)

    def boolean(self, key: str, *, default: bool = False) -> bool:
        """An optional true/false (``default`` when absent or bad)."""
        present, v = self.get(key, False, default)
        if not present:
            return default
        b = self.check.boolean(self.sub(key), v)
        return default if b is None else b

    def enum(self, key: str, cls: type[enum.Enum], *, required: bool = True):
        present, v = self.get(key, required)
        if not present:
            return None
        return self.check.enum(self.sub(key), v, cls)

    def vector(self, key: str, n: int = 3, *, required: bool = True, positive: bool = False,
               nonzero: bool = False) -> tuple[float, ...] | None:
        present, v = self.get(key, required)
        if not present:
            return None
        return self.check.vector(self.sub(key), v, n, positive=positive, nonzero=nonzero)

    def entries(self, key: str, what: str) -> dict[str, Any]:
        """The mapping of named entries under ``key`` (``{}`` when missing or bad; an empty
        one is reported)."""
        present, v = self.get(key)
        if not present:
            return {}
        if not isinstance(v, dict):
            self.reject(key, v, f"must be a mapping of {what} by name")
            return {}
        if not v:
            self.reject(key, v, f"must list at least one {what}")
        for name in v:
            self.check.name(self.sub(key) + (name,), name)
        return v


def top_mapping(src: YamlSource, allowed: Iterable[str]) -> YamlMap:
    """The document of ``src`` as a :class:`YamlMap` (an empty file is reported)."""
    allowed = tuple(allowed)
    data = src.data
    if data is None:
        if not src.problems:
            src.problem((), "the file is empty (expected keys " + ", ".join(allowed) + ")")
        return YamlMap(src, (), {}, allowed)
    return YamlMap(src, (), data, allowed, what="a mapping with keys " + ", ".join(allowed))


__all__ = ["MATCH_CUTOFF", "NAME_MAX_CHARS", "NAME_PATTERN", "NAME_RULE", "UNIT_SUFFIXES", "Validator", "YamlMap", "close_match", "describe",
           "did_you_mean", "is_number", "name_problem", "split_unit", "top_mapping", "unknown_key",
           "unit_key", "unknown_name"]
