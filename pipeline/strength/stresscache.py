"""Content-addressed cache of unit-load FEA solutions, in the pipeline's one store.

An entry is one mesh level of one printed part's load case, solved at unit load (1 N total
along the case's force, :meth:`pipeline.strength.fea.LoadCase.unit`); the stress stage scales
it by the fall load (linear elasticity, :mod:`pipeline.strength.fea`). Its key is the sha256
of the surface (vertex and triangle arrays, mm), the material, the unit load case (its
direction and regions, not the magnitude), the mesh options, the source of
``pipeline/strength/fea.py`` and the numpy / SciPy / scikit-fem / TetGen versions; so a
change to anything a solution depends on misses the cache, and a change of the load's
magnitude (a mass edit) does not.

Entries live in :class:`pipeline.core.store.Store` ``"stress"`` (``$PDW_CACHE_DIR/stress/``
or ``<repo>/.cache/pdw/stress/``): ``<key>.json`` holds the scalars
(:meth:`pipeline.strength.fea.FeaResult.summary`, SI at 1 N), ``<key>.npz`` the fields the
plots need (:data:`FIELD_NAMES`). Deleting the folder is always safe.
"""

from __future__ import annotations

import hashlib
import io
from functools import lru_cache
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.core.cache import digest, file_digest
from pipeline.core.store import Store

KIND = "stress"
CACHE_VERSION = 2  # 2: unit-load solutions
FIELDS_EXT = "npz"
# finest-mesh fields kept for the plots: element centroids (n, 3) m, part frame; the
# largest von Mises stress at each element's vertices (n,), Pa at unit load (Pa per N)
FIELD_NAMES = ("centroids_m", "von_mises_pa")
FEA_SOURCE = Path(__file__).resolve().parent / "fea.py"
# the distributions whose code a solution depends on (versions read from their metadata,
# so computing a key does not import the mesher and the solver)
LIBRARIES = ("numpy", "scipy", "scikit-fem", "tetgen")


def store(use_cache: bool = True) -> Store:
    """The stress store (default root), or one that holds nothing (``use_cache=False``)."""
    return Store(KIND, True if use_cache else None)


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """Digest of what every solution depends on besides its inputs: fea.py, the libraries."""
    return digest({"cache_version": CACHE_VERSION, "fea_source": file_digest(str(FEA_SOURCE)),
                   "libraries": {n: version(n) for n in LIBRARIES}})


def key_for(vertices_mm: np.ndarray, faces: np.ndarray, *params: Any) -> str:
    """sha256 hex key of a surface and the (dataclass) parameters of an analysis."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(vertices_mm, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(faces, dtype=np.int64).tobytes())
    h.update(digest(list(params)).encode())
    h.update(code_fingerprint().encode())
    return h.hexdigest()


def get(st: Store, key: str) -> dict | None:
    """The cached summary for ``key``, or None (missing or unreadable entry)."""
    hit = st.get_json(key)
    return hit if isinstance(hit, dict) else None


def put(st: Store, key: str, summary: dict) -> None:
    """Store ``summary`` (JSON-able scalars) under ``key``."""
    st.put_json(key, summary)


def get_fields(st: Store, key: str) -> dict[str, np.ndarray] | None:
    """The cached plot fields of ``key`` (:data:`FIELD_NAMES`), or None."""
    data = st.get_bytes(key, FIELDS_EXT)
    if data is None:
        return None
    try:
        with np.load(io.BytesIO(data)) as d:
            return {n: d[n] for n in FIELD_NAMES}
    except (OSError, ValueError, KeyError):
        return None  # torn or foreign entry: a miss


def put_fields(st: Store, key: str, fields: dict[str, np.ndarray]) -> None:
    """Store the plot fields (:data:`FIELD_NAMES`) of ``key`` as ``<key>.npz``."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **{n: np.asarray(fields[n]) for n in FIELD_NAMES})
    st.put_bytes(key, FIELDS_EXT, buf.getvalue())


def has(st: Store, key: str, with_fields: bool = False) -> bool:
    """Whether ``key``'s scalars (and with ``with_fields`` its plot fields) are stored."""
    p = st.path(key)
    if p is None or not p.is_file():
        return False
    return not with_fields or st.path(key, FIELDS_EXT).is_file()


__all__ = ["CACHE_VERSION", "FIELD_NAMES", "FIELDS_EXT", "KIND", "code_fingerprint", "get",
           "get_fields", "has", "key_for", "put", "put_fields", "store"]
