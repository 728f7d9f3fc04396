"""Content-addressed cache of FEA results (scalars only).

Key = sha256 of the surface (vertex and triangle arrays, mm), the material, the load case,
the mesh options, the source of ``pipeline/strength/fea.py`` and the scikit-fem / TetGen versions;
so any change to what a result depends on misses the cache. Entries are small JSON files
in ``$PDW_CACHE_DIR/stress/`` or ``<repo>/.cache/pdw/stress/`` (``.cache/`` is gitignored).
Deleting the folder is always safe.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import json
import os
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.core.atomic import dumps_json, write_text

CACHE_VERSION = 1
REPO_ROOT = Path(__file__).resolve().parents[2]


def cache_dir() -> Path:
    """``$PDW_CACHE_DIR/stress`` or ``<repo>/.cache/pdw/stress``."""
    env = os.environ.get("PDW_CACHE_DIR")
    base = Path(env) if env else REPO_ROOT / ".cache" / "pdw"
    return base / "stress"


def _plain(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {"__type__": type(obj).__name__,
                **{f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}}
    if isinstance(obj, enum.Enum):
        return obj.value
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return repr(float(obj))
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    return obj


@lru_cache(maxsize=1)
def _code_fingerprint() -> str:
    import skfem
    import tetgen

    src = (Path(__file__).parent / "fea.py").read_bytes()
    versions = f"{skfem.__version__}|{getattr(tetgen, '__version__', '?')}|{CACHE_VERSION}"
    return hashlib.sha256(src + versions.encode()).hexdigest()


def key_for(vertices_mm: np.ndarray, faces: np.ndarray, *params: Any) -> str:
    """sha256 hex key of a surface and the (dataclass) parameters of an analysis."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(vertices_mm, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(faces, dtype=np.int64).tobytes())
    h.update(json.dumps(_plain(params), sort_keys=True).encode())
    h.update(_code_fingerprint().encode())
    return h.hexdigest()


def get(key: str) -> dict | None:
    """The cached summary for ``key``, or None (missing or unreadable entry)."""
    path = cache_dir() / f"{key}.json"
    try:
        return json.loads(path.read_text())
    except (FileNotFoundError, json.JSONDecodeError, OSError):
        return None


def put(key: str, summary: dict) -> None:
    """Store ``summary`` (JSON-able scalars) under ``key``."""
    write_text(cache_dir() / f"{key}.json", dumps_json(summary))
