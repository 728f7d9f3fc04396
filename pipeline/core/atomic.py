"""Atomic, deterministic writes into ``generated/``.

Every output is written to a temporary file in the destination folder and renamed into
place, so a reader never sees a half-written file. ``staged_outputs`` goes further: all
files of one command are staged first and only renamed when the whole command succeeded,
so an error leaves ``generated/`` exactly as it was.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any, Iterator

import yaml


def write_bytes(path: Path | str, data: bytes) -> bool:
    """Write ``data`` atomically; return False (and touch nothing) if the file already holds it."""
    path = Path(path)
    if path.exists() and path.read_bytes() == data:
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".tmp.{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; outputs are ordinary readable files
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return True


def write_text(path: Path | str, text: str) -> bool:
    return write_bytes(path, text.encode("utf-8"))


def dumps_json(obj: Any) -> str:
    """Deterministic JSON: sorted keys, fixed indentation, trailing newline."""
    return json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n"


def dumps_yaml(obj: Any, header: str = "") -> str:
    """Deterministic YAML (insertion order kept, so callers control the layout)."""
    body = yaml.safe_dump(obj, sort_keys=False, default_flow_style=False, width=100,
                          allow_unicode=True)
    return header + body


class Staging:
    """Collects the files of one command; ``commit`` renames them all into place."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self._files: dict[Path, bytes] = {}

    def put_bytes(self, relpath: str | Path, data: bytes) -> None:
        self._files[self.root / relpath] = data

    def put_text(self, relpath: str | Path, text: str) -> None:
        self.put_bytes(relpath, text.encode("utf-8"))

    def put_json(self, relpath: str | Path, obj: Any) -> None:
        self.put_text(relpath, dumps_json(obj))

    def files(self) -> dict[Path, bytes]:
        return dict(self._files)

    def commit(self) -> list[Path]:
        """Write every staged file atomically; return the paths whose content changed."""
        return [p for p, data in sorted(self._files.items()) if write_bytes(p, data)]


@contextlib.contextmanager
def staged_outputs(root: Path | str) -> Iterator[Staging]:
    """``with staged_outputs(out) as st: st.put_text(...)``: nothing is written on error."""
    st = Staging(Path(root))
    yield st
    st.commit()
