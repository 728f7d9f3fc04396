"""Atomic single-file writes and deterministic serialisation.

:func:`write_bytes` writes one file to a temporary file in its folder and renames it into
place, so a reader never sees a half-written file: the content-addressed cache
(:mod:`pipeline.core.store`) and files a user names on the command line use it. An output
folder (``generated/``, ``--out DIR``) is written only through
:class:`pipeline.core.outputs.OutputSet`, which swaps in the whole set of files at once.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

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
