"""pipeline/core: the content-addressed Store, cache digests, atomic writes and the YAML
source with its line map."""

from __future__ import annotations

import enum
import math
import weakref
from dataclasses import dataclass

import pytest

from pipeline.core.atomic import dumps_json, write_bytes
from pipeline.core.outputs import output_set
from pipeline.core.cache import digest, jsonable
from pipeline.core.store import CACHE_ENV, Store, default_root
from pipeline.core.yamlsrc import format_path, load_yaml_source


@dataclass(frozen=True)
class _Point:
    x_m: float
    label: str


class _Side(enum.Enum):
    LEFT = "left"


# --- Store ---------------------------------------------------------------------------------

def test_store_round_trip_at_root_kind_key(tmp_path):
    store = Store("maps", tmp_path)
    store.put_json("abc", {"b": [1, 2.5], "a": None})
    assert (tmp_path / "maps" / "abc.json").is_file()
    assert store.get_json("abc") == {"a": None, "b": [1, 2.5]}
    store.put_bytes("abc", "stl", b"\x00\x01")
    assert store.get_bytes("abc", "stl") == b"\x00\x01"
    assert store.get_json("other") is None


def test_store_unreadable_entry_is_a_miss(tmp_path):
    store = Store("stress", tmp_path)
    (tmp_path / "stress").mkdir()
    (tmp_path / "stress" / "torn.json").write_text('{"a": ')
    assert store.get_json("torn") is None


def test_store_without_root_holds_nothing(tmp_path):
    store = Store("parts", None)
    assert not store.enabled and store.path("k") is None
    store.put_json("k", {"a": 1})
    assert store.get_json("k") is None and store.get_bytes("k", "stl") is None


def test_store_through_json_computes_once_and_reads_back_through_its_parser(tmp_path):
    """A result kept as JSON is read back through the parser; an entry the parser rejects
    is computed again and replaced; a result JSON cannot hold, or no key, is not kept."""
    store = Store("printability", tmp_path)
    calls = []

    def compute(value=1.5):
        calls.append(value)
        return {"x": value}

    def parse(doc):
        return {"x": float(doc["x"])}

    assert store.through_json("k", compute, dict, parse) == {"x": 1.5}
    assert store.through_json("k", lambda: pytest.fail("computed again"), dict, parse) == {"x": 1.5}
    store.put_json("k", ["another", "layout"])
    assert store.through_json("k", compute, dict, parse) == {"x": 1.5} and len(calls) == 2
    assert store.get_json("k") == {"x": 1.5}
    assert math.isnan(store.through_json("nan", lambda: compute(math.nan), dict, parse)["x"])
    assert store.get_json("nan") is None
    assert store.through_json(None, compute, dict, parse) == {"x": 1.5} and len(calls) == 4
    assert Store("printability", None).through_json("k", compute, dict, parse) == {"x": 1.5}
    assert len(calls) == 5


def test_store_default_root_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "c"))
    assert default_root() == tmp_path / "c"
    assert Store("maps").path("k") == tmp_path / "c" / "maps" / "k.json"
    monkeypatch.delenv(CACHE_ENV)
    assert default_root().parts[-2:] == (".cache", "pdw")


# --- digests -------------------------------------------------------------------------------

def test_digest_is_canonical_and_sensitive():
    base = {"b": 1.0, "a": (_Point(0.25, "hip"), _Side.LEFT)}
    assert digest(base) == digest({"a": [_Point(0.25, "hip"), _Side.LEFT], "b": 1.0})
    assert len(digest(base)) == 64
    # the smallest change of a float, a field or an enum gives another key
    assert digest(dict(base, b=math.nextafter(1.0, 2.0))) != digest(base)
    assert digest(dict(base, a=(_Point(0.25, "knee"), _Side.LEFT))) != digest(base)
    assert digest({"b": 1}) != digest({"b": "1"})


def test_jsonable_keeps_types_and_non_finite_floats():
    assert jsonable(_Point(1.5, "x")) == {"__type__": "_Point", "x_m": 1.5, "label": "x"}
    assert jsonable(_Side.LEFT) == {"__enum__": "_Side", "value": "left"}
    assert jsonable([math.inf, -math.inf]) == ["inf", "-inf"]
    with pytest.raises(TypeError, match="cannot hash a object"):
        jsonable(object())


# --- atomic writes -------------------------------------------------------------------------

def test_write_bytes_skips_identical_content(tmp_path):
    p = tmp_path / "sub" / "f.bin"
    assert write_bytes(p, b"one") is True
    mtime = p.stat().st_mtime_ns
    assert write_bytes(p, b"one") is False and p.stat().st_mtime_ns == mtime
    assert write_bytes(p, b"two") is True and p.read_bytes() == b"two"
    assert [q.name for q in p.parent.iterdir()] == ["f.bin"]  # no temporary left over
    assert p.stat().st_mode & 0o777 == 0o644


def test_staged_outputs_write_nothing_on_error(tmp_path):
    with pytest.raises(RuntimeError):
        with output_set(tmp_path) as st:
            st.put_text("a.txt", "a")
            raise RuntimeError("the command failed")
    assert list(tmp_path.iterdir()) == []
    with output_set(tmp_path) as st:
        st.put_json("b/c.json", {"z": 1, "a": 2})
    assert (tmp_path / "b" / "c.json").read_text() == '{\n  "a": 2,\n  "z": 1\n}\n'


def test_dumps_json_rejects_nan():
    with pytest.raises(ValueError):
        dumps_json({"x": math.nan})


# --- YAML source -----------------------------------------------------------------------

def test_yaml_source_keeps_the_line_of_every_key(tmp_path):
    p = tmp_path / "a.yaml"
    p.write_text("parts:\n  shaft:\n    mass_g: 12\n    bores: [1, 2]\n")
    src = load_yaml_source(p, "a.yaml")
    assert src.problems == [] and src.data == {"parts": {"shaft": {"mass_g": 12, "bores": [1, 2]}}}
    assert src.line(("parts", "shaft", "mass_g")) == 3
    assert src.line(("parts", "shaft", "missing")) == 2       # nearest parent
    assert format_path(("parts", "shaft", "bores", 1)) == "parts.shaft.bores[1]"
    assert format_path(()) == "<document>"


def test_yaml_source_collects_problems_with_file_and_line(tmp_path):
    p = tmp_path / "b.yaml"
    p.write_text("a: 1\nb: !!python/object:os.system x\na: 2\n")
    src = load_yaml_source(p, "b.yaml")
    # a Python tag builds nothing: the value is None and the problem names its line
    assert src.data["b"] is None
    assert src.problems[0].startswith("b.yaml:2: b: value cannot be read"), src.problems
    assert "b.yaml:3: a: duplicate key (first at line 1)" in src.problems
    bad = tmp_path / "c.yaml"
    bad.write_bytes(b"a: [1, 2\n")
    (msg,) = load_yaml_source(bad, "c.yaml").problems
    assert msg.startswith("c.yaml:") and "YAML syntax error" in msg


def test_per_object_keeps_a_result_per_object_and_arguments_while_the_object_lives():
    import gc

    from pipeline.core.memo import per_object

    class Thing:
        pass
    calls = []

    @per_object
    def measure(obj, scale=1):
        calls.append(scale)            # not the object: the memo must not keep it
        return [id(obj), scale]

    a, b = Thing(), Thing()
    assert measure(a) is measure(a) and measure(a, 2) == [id(a), 2]
    assert measure(b) != measure(a) and len(calls) == 3
    # a result computed elsewhere (another process) is the function's from then on
    measure.put(["from", "elsewhere"], b, 5)
    assert measure(b, 5) == ["from", "elsewhere"] and len(calls) == 3
    measure.forget(a)
    measure(a)
    assert len(calls) == 4
    # entries go with their object
    c = Thing()
    measure(c)
    ref = weakref.ref(c)
    del c
    gc.collect()
    assert ref() is None
