"""Cache keys (content digests) and the cache of built printed parts.

A key is the sha256 of everything its result depends on (:func:`digest` of a plain-data
description). A printed part's key (``pipeline.design.build.part_cache_key``) covers the
generator's name and parameters, the source code of the generator's module and of the
shared (non-generator) modules of its package (:func:`generator_sources`),
``pipeline/design/massprops.py``, the material density, print settings and weighed mass,
and the manifold3d/trimesh/numpy versions (:func:`library_versions`). So a re-run with
nothing changed rebuilds nothing, and a change to any of those rebuilds exactly the parts
it affects.

:class:`PartCache` keeps the built parts in the ``parts`` kind of the one store
(:class:`pipeline.core.store.Store`: ``$PDW_CACHE_DIR`` or ``.cache/pdw/`` in the
repository). Deleting it is always safe.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import importlib.metadata
import inspect
import math
import sys
from functools import lru_cache
from pathlib import Path
from typing import Any, Sequence

from pipeline.core.atomic import dumps_json
from pipeline.core.store import Store

CACHE_VERSION = 1  # bump when pipeline/design/build.py:make_part changes what it computes
PART_KIND = "parts"


def jsonable(obj: Any) -> Any:
    """Plain JSON data of dataclasses, Enums, tuples, numbers (floats exact via repr)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {"__type__": type(obj).__qualname__,
                **{f.name: jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}}
    if isinstance(obj, enum.Enum):
        return {"__enum__": type(obj).__qualname__, "value": jsonable(obj.value)}
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, float):
        return repr(obj) if not math.isfinite(obj) else obj
    if obj is None or isinstance(obj, (bool, int, str)):
        return obj
    if hasattr(obj, "tolist"):  # numpy
        return jsonable(obj.tolist())
    raise TypeError(f"cannot hash a {type(obj).__name__} for the cache: {obj!r}")


def digest(obj: Any) -> str:
    """sha256 (hex) of the canonical JSON of ``obj``."""
    return hashlib.sha256(dumps_json(jsonable(obj)).encode()).hexdigest()


@lru_cache(maxsize=None)
def file_digest(path: str) -> str:
    """sha256 of a source file's bytes (memoised per process)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def sources_sha256(root: Path, patterns: Sequence[str]) -> str:
    """sha256 over the files of ``root`` matching the glob ``patterns`` (each file's path
    relative to ``root``, then its bytes, in path order): a digest of source code."""
    root = Path(root)
    files = sorted({p for pattern in patterns for p in root.glob(pattern) if p.is_file()})
    h = hashlib.sha256()
    for p in files:
        h.update(p.relative_to(root).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def module_file(obj: Any) -> str:
    """Source file of the module defining ``obj`` (a function or class)."""
    return str(Path(inspect.getsourcefile(obj)).resolve())


def generator_sources(generator: Any, all_generators: dict) -> dict[str, str]:
    """Digests of the sources a generator's output depends on.

    Its own module, plus every module of its package (``parts/``) that is not another
    generator's module (shared helpers: registry, regions, mesh, common code).
    """
    own = module_file(generator.build)
    others = {module_file(g.build) for g in all_generators.values()} - {own}
    package = sys.modules[generator.build.__module__.partition(".")[0]]
    pkg = Path(package.__file__).resolve().parent
    out = {Path(own).name: file_digest(own)}
    for p in sorted(pkg.rglob("*.py")):
        if str(p) not in others and str(p) != own:
            out[str(p.relative_to(pkg))] = file_digest(str(p))
    return out


def library_versions() -> dict[str, str]:
    """Installed versions of the libraries a built part depends on."""
    return {name: importlib.metadata.version(name) for name in ("manifold3d", "trimesh", "numpy")}


class PartCache:
    """Built printed parts: ``<key>.stl`` and ``<key>.json`` (full-precision mass
    properties and the STL's sha256) in the ``parts`` kind of the store.

    Parameters
    ----------
    root : Path, True or None
        The store's root (:class:`pipeline.core.store.Store`): ``True`` for the default,
        ``None`` or ``False`` for no cache.
    """

    def __init__(self, root: Path | str | bool | None = True):
        self.store = Store(PART_KIND, root)

    def get(self, key: str) -> tuple[bytes, dict] | None:
        """(STL bytes, metadata) of ``key``, or None (missing, torn or corrupted)."""
        data = self.store.get_json(key)
        blob = self.store.get_bytes(key, "stl")
        if not isinstance(data, dict) or blob is None:
            return None
        if data.get("stl_sha256") != hashlib.sha256(blob).hexdigest():
            return None  # torn or corrupted entry: rebuild
        return blob, data

    def put(self, key: str, stl: bytes, data: dict) -> None:
        with self.store.writing():   # the STL and its metadata as one entry
            self.store.put_bytes(key, "stl", stl)
            self.store.put_json(key, dict(data, stl_sha256=hashlib.sha256(stl).hexdigest()))


__all__ = ["CACHE_VERSION", "PART_KIND", "PartCache", "digest", "file_digest",
           "generator_sources", "jsonable", "library_versions"]
