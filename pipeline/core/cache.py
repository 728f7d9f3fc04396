"""Content-addressed cache of built printed parts (STL bytes and mass properties).

An entry's key is the sha256 of everything its result depends on: the generator's name
and parameters, the source code of the generator's module and of the shared (non-generator)
modules of ``parts/``, ``pipeline/design/massprops.py``, the material density, print settings and
weighed mass, and the manifold3d/trimesh versions. So a re-run with nothing changed
rebuilds nothing, and a change to any of those rebuilds exactly the parts it affects.

The cache lives in ``.cache/pdw/parts/`` next to the BOM directory (the repository root for
the default ``bom/``; ``.cache/`` is gitignored) or in ``$PDW_CACHE_DIR``. Deleting it is
always safe.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import inspect
import json
import math
import os
from functools import lru_cache
from pathlib import Path
from typing import Any

from pipeline.core.atomic import dumps_json, write_bytes

CACHE_VERSION = 1  # bump when pipeline/design/build.py:make_part changes what it computes


def default_cache_dir(bom_dir: Path) -> Path:
    """``$PDW_CACHE_DIR`` or ``<parent of bom_dir>/.cache/pdw``."""
    env = os.environ.get("PDW_CACHE_DIR")
    if env:
        return Path(env)
    return Path(bom_dir).resolve().parent / ".cache" / "pdw"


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


def module_file(obj: Any) -> str:
    """Source file of the module defining ``obj`` (a function or class)."""
    return str(Path(inspect.getsourcefile(obj)).resolve())


def generator_sources(generator: Any, all_generators: dict) -> dict[str, str]:
    """Digests of the sources a generator's output depends on.

    Its own module, plus every module of ``parts/`` that is not another generator's module
    (shared helpers: registry, regions, mesh, common code).
    """
    import parts

    own = module_file(generator.build)
    others = {module_file(g.build) for g in all_generators.values()} - {own}
    pkg = Path(parts.__file__).resolve().parent
    out = {Path(own).name: file_digest(own)}
    for p in sorted(pkg.rglob("*.py")):
        if str(p) not in others and str(p) != own:
            out[str(p.relative_to(pkg))] = file_digest(str(p))
    return out


def library_versions() -> dict[str, str]:
    import manifold3d
    import numpy
    import trimesh

    return {"manifold3d": getattr(manifold3d, "__version__", "?"), "trimesh": trimesh.__version__,
            "numpy": numpy.__version__}


class PartCache:
    """``<dir>/parts/<key>.stl`` and ``<key>.json`` (full-precision mass properties)."""

    def __init__(self, root: Path | None):
        self.root = None if root is None else Path(root) / "parts"

    def get(self, key: str) -> tuple[bytes, dict] | None:
        if self.root is None:
            return None
        stl, meta = self.root / f"{key}.stl", self.root / f"{key}.json"
        try:
            data = json.loads(meta.read_text())
            blob = stl.read_bytes()
        except (OSError, ValueError):
            return None
        if data.get("stl_sha256") != hashlib.sha256(blob).hexdigest():
            return None  # torn or corrupted entry: rebuild
        return blob, data

    def put(self, key: str, stl: bytes, data: dict) -> None:
        if self.root is None:
            return
        data = dict(data, stl_sha256=hashlib.sha256(stl).hexdigest())
        try:
            write_bytes(self.root / f"{key}.stl", stl)
            write_bytes(self.root / f"{key}.json", dumps_json(data).encode())
        except OSError:
            pass  # a cache that cannot be written is not an error


__all__ = ["CACHE_VERSION", "PartCache", "default_cache_dir", "digest", "file_digest",
           "generator_sources", "jsonable", "library_versions"]
