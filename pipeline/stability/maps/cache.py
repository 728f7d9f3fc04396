"""The maps' cache: one entry per map in the pipeline's store (``Store("maps")``:
``<root>/maps/<key>.json``, root ``$PDW_CACHE_DIR`` or ``.cache/pdw``), keyed by
:func:`map_key`."""

from __future__ import annotations

from pathlib import Path

from pipeline.core.cache import digest, jsonable
from pipeline.core.store import Store
# The package defines MAPS_VERSION; it is read at call time, so the package's value is the
# one the keys follow.
from pipeline.stability import maps as maps_package
from pipeline.stability.maps.axes import MapRequest
from pipeline.stability.maps.options import MapOptions


def map_key(spec, request: MapRequest, options: MapOptions) -> str:
    """sha256 (hex) of everything a map depends on: the parameter, its axis, the slopes,
    the walker, the options and the behaviour versions (``MAPS_VERSION`` and the
    spec's engine versions)."""
    return digest({"maps_version": maps_package.MAPS_VERSION, "parameter": request.axis.name,
                   "axis": jsonable(request.axis), "slopes": list(request.slopes),
                   "seed_slopes": list(request.seed_slopes), "walker": spec.cache_key(),
                   "options": jsonable(options), "engine": spec.version()})


class MapCache:
    """``get(key)`` / ``put(key, entry)`` of maps' JSON entries (``MapResult.to_dict``).

    Parameters
    ----------
    root : Path, True or None
        The store's root (entries in ``<root>/maps/``); ``True`` (default) for
        :func:`pipeline.core.store.default_root`, ``None`` for a cache that holds nothing.
    """

    def __init__(self, root: Path | str | bool | None = True):
        self.store = Store("maps", root)

    def get(self, key: str) -> dict | None:
        """The entry of ``key``, or None (absent or unreadable)."""
        return self.store.get_json(key)

    def put(self, key: str, data: dict) -> None:
        self.store.put_json(key, data)


__all__ = ["MapCache", "map_key"]
