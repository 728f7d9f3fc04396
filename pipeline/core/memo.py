"""Results of a function of an immutable object, kept while the object lives.

``@per_object`` keeps ``fn(obj, *args)`` per object (by identity: a
:class:`pipeline.design.build.Design` is frozen and hashed by identity) and per ``args``, so
the stages of one run that ask the same question of one design share the answer.
``fn.put(result, obj, *args)`` keeps a result computed elsewhere (in a process of its own,
whose own memo the caller cannot see) as the function's, so the later callers in this
process read it instead of computing it again. Entries go with their object (weak keys).
"""

from __future__ import annotations

import functools
import threading
import weakref
from typing import Any, Callable, TypeVar

F = TypeVar("F", bound=Callable[..., Any])
_MISSING = object()


def per_object(fn: F) -> F:
    """``fn(obj, *args)`` memoised per ``obj`` (weakly, by identity) and per positional
    ``args`` (hashable); adds ``fn.put(result, obj, *args)`` and ``fn.forget(obj)``. A
    result is computed outside the lock, so two threads asking at once may both compute it
    (the same result: ``fn`` must be a function of its arguments)."""
    memo: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
    lock = threading.Lock()

    @functools.wraps(fn)
    def wrapper(obj, *args):
        with lock:
            got = memo.get(obj, {}).get(args, _MISSING)
        if got is not _MISSING:
            return got
        result = fn(obj, *args)
        put(result, obj, *args)
        return result

    def put(result, obj, *args) -> None:
        with lock:
            memo.setdefault(obj, {})[args] = result

    def forget(obj) -> None:
        with lock:
            memo.pop(obj, None)

    wrapper.put = put            # type: ignore[attr-defined]
    wrapper.forget = forget      # type: ignore[attr-defined]
    return wrapper               # type: ignore[return-value]


__all__ = ["per_object"]
