"""Fuzz the BOM loader: whatever the files contain, load_bom returns a Bom or raises
ValidationError (never another exception), and each problem names a file and a line."""

from __future__ import annotations

import copy
import os
import re
import shutil
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline.core.errors import ValidationError
from pipeline.design.bom import BOM_FILES, Bom, load_bom

BOM = Path(__file__).resolve().parents[1] / "bom"
TEXTS = {n: (BOM / n).read_text() for n in BOM_FILES}
DATA = {n: yaml.safe_load(t) for n, t in TEXTS.items()}
PROBLEM = re.compile(r"^.+\.yaml:\d+: \S.*")

N = int(os.environ.get("PDW_FUZZ_EXAMPLES", "60"))  # raise for a longer local fuzz run
FUZZ = settings(max_examples=N, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _load_with(name: str, text: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp) / "bom"
        shutil.copytree(BOM, d)
        (d / name).write_text(text)
        try:
            result = load_bom(d)
        except ValidationError as exc:
            assert exc.problems
            for p in exc.problems:
                assert PROBLEM.match(p), p
                assert name in p or any(n in p for n in BOM_FILES), p
        else:
            assert isinstance(result, Bom)


scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                    st.floats(allow_nan=True, allow_infinity=True),
                    st.text(max_size=12), st.sampled_from(["from_density", "estimate", "tube", "petg",
                                                           "shaft_6x200", "outer", "-1", "1e999"]))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4),
    st.dictionaries(st.one_of(st.text(max_size=8), st.sampled_from(
        ["mass_g", "quantity", "kind", "part", "position_mm", "params", "material", "length_mm"])),
        inner, max_size=4)), max_leaves=12)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


def _replace(node, path, value):
    if not path:
        return value
    node[path[0]] = _replace(node[path[0]], path[1:], value)
    return node


@pytest.mark.slow
@FUZZ
@given(st.data())
def test_random_subtree_replacement(data):
    name = data.draw(st.sampled_from(BOM_FILES))
    tree = copy.deepcopy(DATA[name])
    paths = list(_paths(tree))
    path = data.draw(st.sampled_from(paths))
    tree = _replace(tree, path, data.draw(values))
    _load_with(name, yaml.safe_dump(tree, allow_unicode=True))


@pytest.mark.slow
@FUZZ
@given(st.data())
def test_random_text_mutations(data):
    name = data.draw(st.sampled_from(BOM_FILES))
    text = TEXTS[name]
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text)))
        j = min(len(text), i + data.draw(st.integers(0, 30)))
        junk = data.draw(st.text(alphabet=":-[]{}&*!|>'\"#,? \n\t0123456789abcxyz_.<%@`\\",
                                 max_size=12))
        text = text[:i] + junk + text[j:]
    _load_with(name, text)


@pytest.mark.slow
@settings(max_examples=max(1, N // 2), deadline=None)
@given(st.sampled_from(BOM_FILES), values)
def test_random_whole_document(name, doc):
    _load_with(name, yaml.safe_dump(doc))


def test_alias_bomb_is_rejected():
    bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
        for p, c in zip("abcdefgh", "bcdefghi"))
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp) / "bom"
        shutil.copytree(BOM, d)
        (d / "targets.yaml").write_text(bomb)
        try:
            load_bom(d)
        except ValidationError as exc:
            assert any("too large" in p for p in exc.problems)
        else:
            raise AssertionError("alias bomb accepted")
