"""One content-addressed store for every cache of the pipeline.

Each cache is a *kind* (``parts``, ``stress``, ``maps``, ...) under one root:
``<root>/<kind>/<key>.<ext>``. A key is the sha256 (hex) of everything the entry depends
on (:func:`pipeline.core.cache.digest`), so an entry is never stale: a change to any input
gives another key. The root is ``$PDW_CACHE_DIR`` when set, else ``.cache/pdw/`` in the
repository (``.cache/`` is gitignored). Deleting the root is always safe.

Writes are atomic per file (:func:`pipeline.core.atomic.write_bytes`), an entry of several
files is written under the kind's lock (:meth:`Store.writing`, the lock of
:mod:`pipeline.core.outputs` on ``<root>/.<kind>.pdw-lock``) and verified when read, and an
entry that cannot be read (missing, torn, corrupted) is a miss, never an error. A store whose
root is ``None`` holds nothing (``--no-cache``).
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
from typing import Any, Callable, Iterator, TypeVar

from pipeline.core.atomic import dumps_json, write_bytes
from pipeline.core.outputs import FolderLock

T = TypeVar("T")
REPO_ROOT = Path(__file__).resolve().parents[2]
CACHE_ENV = "PDW_CACHE_DIR"


def default_root() -> Path:
    """``$PDW_CACHE_DIR`` or ``<repository>/.cache/pdw``."""
    env = os.environ.get(CACHE_ENV)
    return Path(env) if env else REPO_ROOT / ".cache" / "pdw"


class Store:
    """The entries of one kind: ``<root>/<kind>/<key>.<ext>``.

    Parameters
    ----------
    kind : str
        The cache's name, a folder under the root (``"parts"``, ``"stress"``, ``"maps"``).
    root : Path, True or None
        The store's root; ``True`` (default) for :func:`default_root`, ``None`` for a
        store that holds nothing.
    """

    def __init__(self, kind: str, root: Path | str | bool | None = True):
        if root is True:
            root = default_root()
        self.kind = kind
        self.dir = None if root in (None, False) else Path(root) / kind

    @property
    def enabled(self) -> bool:
        return self.dir is not None

    def path(self, key: str, ext: str = "json") -> Path | None:
        """Where the entry ``key`` with extension ``ext`` lives (None: no store)."""
        return None if self.dir is None else self.dir / f"{key}.{ext}"

    def get_bytes(self, key: str, ext: str) -> bytes | None:
        p = self.path(key, ext)
        if p is None:
            return None
        try:
            return p.read_bytes()
        except OSError:
            return None

    def put_bytes(self, key: str, ext: str, data: bytes) -> None:
        p = self.path(key, ext)
        if p is None:
            return
        try:
            write_bytes(p, data)
        except OSError:
            pass  # a cache that cannot be written is not an error

    @contextlib.contextmanager
    def writing(self) -> Iterator[None]:
        """Hold the kind's exclusive lock while the files of one entry are written (a lock
        that cannot be created, e.g. a read-only cache, is skipped: the cache is optional)."""
        if self.dir is None:
            yield
            return
        lock = FolderLock(self.dir)
        try:
            lock.__enter__()
        except OSError:
            yield
            return
        try:
            yield
        finally:
            lock.__exit__(None, None, None)

    def get_json(self, key: str) -> Any | None:
        data = self.get_bytes(key, "json")
        if data is None:
            return None
        try:
            return json.loads(data)
        except ValueError:
            return None

    def put_json(self, key: str, obj: Any) -> None:
        self.put_bytes(key, "json", dumps_json(obj).encode())

    def through_json(self, key: str | None, compute: Callable[[], T],
                     to_doc: Callable[[T], Any], from_doc: Callable[[Any], T]) -> T:
        """``compute()``, kept under ``key`` as the JSON document ``to_doc`` makes of it:
        read back through ``from_doc`` when the store holds a readable entry (one that
        ``from_doc`` rejects with KeyError, TypeError or ValueError, an entry of another
        layout, is a miss), else computed and written (a document JSON cannot hold, a
        non-finite number, is not kept). Computed alone when ``key`` is None or the store
        holds nothing."""
        if key is None or not self.enabled:
            return compute()
        doc = self.get_json(key)
        if doc is not None:
            try:
                return from_doc(doc)
            except (KeyError, TypeError, ValueError):
                pass                    # another layout: computed again
        result = compute()
        try:
            self.put_json(key, to_doc(result))
        except ValueError:
            pass                        # NaN or inf: not kept
        return result


__all__ = ["CACHE_ENV", "Store", "default_root"]
