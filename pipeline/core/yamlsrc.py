"""Safe YAML loading that keeps the source line of every key and value.

``load_yaml_source(path)`` parses with a subclass of PyYAML's ``SafeLoader`` only (compose,
then the safe constructor for scalars), so no Python object can be built from the file.
The subclass (:class:`InputLoader`) reads floats as YAML 1.2 does: ``1e308``, ``1E-3``
and ``+5e2`` are numbers (YAML 1.1, PyYAML's default, wants a dot and reads them as text). It returns a
``YamlSource``: the plain data (dicts, lists, scalars) and a map from a *path* (tuple of
mapping keys and sequence indices) to the 1-based line of the node. Problems (syntax
errors, duplicate keys, non-string keys, tags, alias bombs) are collected, not raised.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

Path_ = tuple  # a data path: tuple[str | int, ...]

_PLAIN = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$")
MAX_NODES = 200_000  # guards against alias expansion bombs
MAX_DEPTH = 64

_MAP_TAG = "tag:yaml.org,2002:map"
_SEQ_TAG = "tag:yaml.org,2002:seq"
_FLOAT_TAG = "tag:yaml.org,2002:float"

# YAML 1.2 core-schema floats in exponent form without a dot (``1e3``, ``-2E-5``,
# ``+5e2``), which YAML 1.1's resolver leaves as text. The 1.1 forms with a dot are
# already floats.
_EXPONENT_FLOAT = re.compile(r"^[-+]?[0-9]+[eE][-+]?[0-9]+$")


class InputLoader(yaml.SafeLoader):
    """``SafeLoader`` with YAML 1.2's exponent floats; its own resolver table, so the
    global ``SafeLoader`` is left as it is."""


InputLoader.yaml_implicit_resolvers = {k: list(v) for k, v in
                                       yaml.SafeLoader.yaml_implicit_resolvers.items()}
InputLoader.add_implicit_resolver(_FLOAT_TAG, _EXPONENT_FLOAT, list("-+0123456789"))


def format_path(path: Path_) -> str:
    """``("parts", "shaft", "mass_g")`` → ``"parts.shaft.mass_g"``; indices as ``[3]``."""
    out = ""
    for p in path:
        if isinstance(p, int):
            out += f"[{p}]"
        elif _PLAIN.match(str(p)):
            out += ("." if out else "") + str(p)
        else:  # blank or odd keys are quoted so the message stays readable
            out += f"[{str(p)!r}]"
    return out or "<document>"


@dataclass
class YamlSource:
    """One YAML file: plain data, line map, raw bytes and the problems found while parsing."""

    path: Path
    display: str
    raw: bytes
    data: Any = None
    lines: dict = field(default_factory=dict)      # path → line of the value node
    key_lines: dict = field(default_factory=dict)  # path → line of the key node
    problems: list = field(default_factory=list)
    read_failed: bool = False  # unreadable, not UTF-8 or not YAML: nothing else is checked

    def line(self, path: Path_) -> int:
        """Line of ``path``'s key (if a mapping entry) or value; else of the nearest parent."""
        p = tuple(path)
        while p:
            if p in self.key_lines:
                return self.key_lines[p]
            if p in self.lines:
                return self.lines[p]
            p = p[:-1]
        return self.lines.get((), 1)

    def value_line(self, path: Path_) -> int:
        """Line of ``path``'s value node (falls back to :meth:`line`)."""
        return self.lines.get(tuple(path)) or self.line(path)

    def message(self, path: Path_, message: str, *, value_line: bool = False) -> str:
        """``"<file>:<line>: <path>: <message>"`` (not recorded)."""
        line = self.value_line(path) if value_line else self.line(path)
        return f"{self.display}:{line}: {format_path(path)}: {message}"

    def problem(self, path: Path_, message: str, *, value_line: bool = False) -> None:
        """Record ``"<file>:<line>: <path>: <message>"``."""
        self.problems.append(self.message(path, message, value_line=value_line))


class _Walker:
    def __init__(self, src: YamlSource, loader: yaml.SafeLoader):
        self.src = src
        self.loader = loader
        self.count = 0
        self.too_big = False

    def walk(self, node: yaml.Node, path: Path_, depth: int, active: frozenset) -> Any:
        self.count += 1
        if self.count > MAX_NODES or depth > MAX_DEPTH or id(node) in active:
            if not self.too_big:
                self.too_big = True
                self.src.problem(path, "document too large or too deeply nested "
                                       "(recursive or exploding aliases are not allowed)")
            return None
        self.src.lines.setdefault(path, node.start_mark.line + 1)
        if isinstance(node, yaml.MappingNode):
            if node.tag != _MAP_TAG:
                self.src.problem(path, f"tag {node.tag!r} is not allowed", value_line=True)
                return None
            out: dict = {}
            inner = active | {id(node)}
            for key_node, value_node in node.value:
                line = key_node.start_mark.line + 1
                if not isinstance(key_node, yaml.ScalarNode):
                    self.src.problems.append(
                        f"{self.src.display}:{line}: {format_path(path)}: "
                        "a key must be a plain name, found a mapping or list")
                    continue
                key = self._scalar(key_node, path)
                if key == "<<" or key_node.tag == "tag:yaml.org,2002:merge":
                    self.src.problems.append(f"{self.src.display}:{line}: {format_path(path)}: "
                                             "merge keys (<<) are not allowed")
                    continue
                if not isinstance(key, str):
                    self.src.problems.append(
                        f"{self.src.display}:{line}: {format_path(path)}: key {key!r} must "
                        "be a name (text), found " + type(key).__name__)
                    continue
                sub = path + (key,)
                if key in out:
                    self.src.problems.append(
                        f"{self.src.display}:{line}: {format_path(sub)}: duplicate key "
                        f"(first at line {self.src.key_lines.get(sub, '?')})")
                    continue
                self.src.key_lines[sub] = line
                out[key] = self.walk(value_node, sub, depth + 1, inner)
            return out
        if isinstance(node, yaml.SequenceNode):
            if node.tag != _SEQ_TAG:
                self.src.problem(path, f"tag {node.tag!r} is not allowed", value_line=True)
                return None
            inner = active | {id(node)}
            return [self.walk(v, path + (i,), depth + 1, inner) for i, v in enumerate(node.value)]
        return self._scalar(node, path)

    def _scalar(self, node: yaml.Node, path: Path_) -> Any:
        try:
            return self.loader.construct_object(node, deep=True)
        except (yaml.YAMLError, ValueError, TypeError, OverflowError) as exc:
            msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            self.src.problems.append(f"{self.src.display}:{node.start_mark.line + 1}: "
                                     f"{format_path(path)}: value cannot be read ({msg})")
            return None


def load_yaml_source(path: Path, display: str | None = None) -> YamlSource:
    """Read ``path`` safely; never raises for bad content (problems go in ``.problems``)."""
    path = Path(path)
    display = display or str(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        src = YamlSource(path, display, b"", read_failed=True)
        src.problems.append(f"{display}:1: <file>: cannot be read ({exc.strerror or exc})")
        return src
    src = YamlSource(path, display, raw)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        column = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        src.problems.append(f"{display}:{line}: <file>: not UTF-8 text ({exc.reason}: byte "
                            f"0x{raw[exc.start]:02x} at column {column})")
        src.read_failed = True
        return src
    loader = InputLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            src.data = None
            return src
        src.data = _Walker(src, loader).walk(node, (), 0, frozenset())
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else 1
        what = " ".join(x for x in (exc.context, exc.problem) if x)
        src.problems.append(f"{display}:{line}: <syntax>: YAML syntax error: {what}")
        src.read_failed = True
    except yaml.YAMLError as exc:
        src.problems.append(f"{display}:1: <syntax>: YAML error: {exc}")
        src.read_failed = True
    except RecursionError:
        src.problems.append(f"{display}:1: <file>: nested too deeply")
        src.read_failed = True
    finally:
        loader.dispose()
    return src
