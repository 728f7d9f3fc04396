"""Compile a function over given callees: the one specialisation mechanism of the package.

The integrators (:mod:`~pipeline.dynamics.numerics.dopri5`,
:mod:`~pipeline.dynamics.numerics.bdf`) are written once and run on any model's
``rhs``/``mon``; the kneed walker's kernels (:mod:`pipeline.dynamics.kneed_eom`) run
numba-compiled (over the compiled generated functions) and as plain Python (over the
Python ones, for the scipy reference engine). Each such function is a *template*: an
ordinary module-level function that calls some of its collaborators by a global name
(``rhs``, ``mon``, ``mass_matrix``, …). :func:`specialise` compiles a template with those
names bound to given functions::

    step = specialise(_rk_step, tag, rhs=rhs)
    integrate = specialise(_integrate, tag, rhs=rhs, mon=mon, _rk_step=step)

and :func:`bind_globals` does the same without compiling (a plain Python function).

How: the template's code object is re-created as a function whose globals are the
template module's plus the given callees (numba resolves globals at compile time and
inlines the callees). Why not a closure over the callees: numba's disk cache keys a
closure on its pickled cells, and a compiled function pickles with a per-process id, so
every process would recompile (measured with numba 0.68: a cache miss in each new
process); a function passed as an argument is not cacheable either. Compile time is a
minute per clone, and the maps run many processes.

Cache names: numba's disk cache checks only the file that defines a function, not its
callees in other files. :func:`specialise` therefore names each compiled function after
the template, the caller's ``tag`` (unique per set of callees, e.g. a digest of the
model's sources) and :data:`NUMERICS_DIGEST` (this package's sources), so that a change
of any of them compiles afresh instead of loading stale code.
"""

from __future__ import annotations

import hashlib
import types
from pathlib import Path
from typing import Callable, Iterable

from numba import njit


def source_digest(files: Iterable[str | Path]) -> str:
    """First 12 hex digits of the SHA-1 of the files' bytes, in the given order."""
    h = hashlib.sha1()
    for f in files:
        h.update(Path(f).read_bytes())
    return h.hexdigest()[:12]


NUMERICS_DIGEST = source_digest(sorted(Path(__file__).parent.glob("*.py")))
"""Digest of the sources of :mod:`pipeline.dynamics.numerics` (part of every compiled name)."""


def bind_globals(template: Callable, **callees: Callable) -> Callable:
    """``template`` as a plain Python function whose global names ``callees`` refer to
    the given functions (its other globals: the template's module)."""
    g = dict(template.__globals__)
    g.update(callees)
    fn = types.FunctionType(template.__code__, g, template.__name__, template.__defaults__)
    fn.__doc__ = template.__doc__
    fn.__qualname__ = template.__qualname__
    return fn


def specialise(template: Callable, tag: str, **callees: Callable) -> Callable:
    """``numba.njit(cache=True)`` of ``template`` with the global names ``callees`` bound
    to the given (compiled) functions.

    Parameters
    ----------
    template : function
        Module-level function calling the callees by their global names.
    tag : str
        Unique per set of callees (and their sources): part of the cache name.
    **callees : numba functions
        Name → compiled function.
    """
    fn = bind_globals(template, **callees)
    fn.__qualname__ = f"{template.__name__}_{tag}_{NUMERICS_DIGEST}"
    return njit(cache=True)(fn)
