"""A content-addressed cache of report figures: a figure's PNG bytes under the digest of
its inputs, of the source of the module that draws it and of the libraries and matplotlib
settings that shape its pixels (the ``figures`` kind of :class:`pipeline.core.store.Store`).

An entry is the bytes the plotting function returned for exactly those inputs and that code,
so a figure read back is the figure drawn again, byte for byte (the plotting functions are
deterministic: :func:`pipeline.report.plots.png_bytes`). What changes with a design edit
(e.g. a mass) changes the inputs of the figures that show it and nothing else: the other
figures (part thumbnails of unchanged meshes, segments whose placements did not change) are
read instead of drawn.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
from pathlib import Path
from typing import Any, Callable

import matplotlib

from pipeline.core.cache import digest, file_digest, jsonable, module_file
from pipeline.core.store import Store

FIGURE_KIND = "figures"   # the cache kind of report figures
FIGURE_VERSION = 1        # layout of a figure key
# the libraries whose versions a figure's pixels depend on (with matplotlib's FreeType)
LIBRARIES = ("matplotlib", "numpy", "pillow")


def _inputs(obj: Any) -> Any:
    """JSON data of a figure's argument; bytes (an STL) by their sha256."""
    if isinstance(obj, (bytes, bytearray, memoryview)):
        return {"sha256": hashlib.sha256(bytes(obj)).hexdigest()}
    if isinstance(obj, (list, tuple)):
        return [_inputs(v) for v in obj]
    if isinstance(obj, dict):
        return {str(k): _inputs(v) for k, v in obj.items()}
    return jsonable(obj)


@functools.lru_cache(maxsize=1)
def _library_versions() -> dict[str, str]:
    """The installed versions of :data:`LIBRARIES` (fixed for the life of a process; read
    once: the package metadata is slow to look up for each figure)."""
    return {name: importlib.metadata.version(name) for name in LIBRARIES}


def _rendering() -> dict:
    """What shapes a figure's pixels besides its code and inputs: library versions and the
    matplotlib settings in force (a user's matplotlibrc included)."""
    settings = hashlib.sha256(repr(sorted(matplotlib.rcParams.items())).encode()).hexdigest()
    return {"versions": dict(_library_versions()),
            "freetype": matplotlib.ft2font.__freetype_version__, "backend":
            matplotlib.get_backend(), "rc": settings}


class FigureCache:
    """Figures by :func:`figure_key`; ``root`` as :class:`pipeline.core.store.Store`'s
    (``None``: no cache, every figure drawn)."""

    def __init__(self, root: Path | str | bool | None = True):
        self.store = Store(FIGURE_KIND, root)

    def figure(self, draw: Callable[..., bytes], *args: Any) -> bytes:
        """``draw(*args)`` (PNG bytes), read from the cache when it holds the same key."""
        if self.store.dir is None:
            return draw(*args)
        key = figure_key(draw, args)
        data = self.store.get_bytes(key, "png")
        if data is None:
            data = draw(*args)
            self.store.put_bytes(key, "png", data)
        return data


def figure_key(draw: Callable[..., bytes], args: tuple) -> str:
    """The key of ``draw(*args)``: its name, the source of its module, the arguments and
    :func:`_rendering`."""
    return digest({"version": FIGURE_VERSION,
                   "figure": f"{draw.__module__}.{draw.__qualname__}",
                   "code": file_digest(module_file(draw)), "inputs": _inputs(list(args)),
                   "rendering": _rendering()})


NO_FIGURE_CACHE = FigureCache(None)

__all__ = ["FIGURE_KIND", "FigureCache", "NO_FIGURE_CACHE", "figure_key"]
