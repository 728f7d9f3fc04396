"""The report's figure cache: a figure read back is the bytes drawn for the same inputs;
another input, code or setting is another entry; a report written with the cache warm is
byte for byte the report drawn from scratch."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib
import pytest

from pipeline.report import figures, plots
from pipeline.report.figures import FigureCache, figure_key

REPO = Path(__file__).resolve().parents[1]
CONTRIBUTIONS = [{"mass_kg": 0.1, "com_m": [0.01, 0.02, 0.0]},
                 {"mass_kg": 0.3, "com_m": [0.0, 0.15, 0.01]}]


def test_a_cached_figure_is_the_drawn_one_and_is_drawn_once(tmp_path, monkeypatch):
    cache = FigureCache(tmp_path)
    drawn = []

    def segment_figure(*args):
        drawn.append(args)
        return plots.segment_figure(*args)
    segment_figure.__module__, segment_figure.__qualname__ = (plots.__name__,
                                                              "segment_figure")
    monkeypatch.setattr(figures, "module_file", lambda fn: plots.__file__)
    args = ("thigh", 0.3, CONTRIBUTIONS, [0.0, 0.1, 0.0])
    first = cache.figure(segment_figure, *args)
    again = cache.figure(segment_figure, *args)
    assert first == again == plots.segment_figure(*args)
    assert len(drawn) == 1
    other = cache.figure(segment_figure, "thigh", 0.31, CONTRIBUTIONS, [0.0, 0.1, 0.0])
    assert len(drawn) == 2 and other != first
    assert len(list((tmp_path / figures.FIGURE_KIND).glob("*.png"))) == 2


def test_the_key_holds_inputs_code_and_settings(monkeypatch):
    stl = b"solid x\nendsolid x\n"
    key = figure_key(plots.part_thumbnail, (stl, "a"))
    assert figure_key(plots.part_thumbnail, (stl, "a")) == key
    assert figure_key(plots.part_thumbnail, (stl + b" ", "a")) != key
    assert figure_key(plots.part_thumbnail, (stl, "b")) != key
    assert figure_key(plots.segment_figure, (stl, "a")) != key
    monkeypatch.setattr(figures, "file_digest", lambda path: "0" * 64)
    assert figure_key(plots.part_thumbnail, (stl, "a")) != key
    monkeypatch.undo()
    with matplotlib.rc_context({"lines.linewidth": 7.0}):
        assert figure_key(plots.part_thumbnail, (stl, "a")) != key


def test_no_cache_draws_every_time(tmp_path):
    cache = FigureCache(None)
    drawn = []
    cache.figure(lambda: drawn.append(1) or b"png")
    cache.figure(lambda: drawn.append(1) or b"png")
    assert drawn == [1, 1]


def test_the_robust_figure_is_read_back_while_robust_json_is_unchanged(tmp_path):
    """The report's P(walk) figure is drawn from robust.json alone: through the figure cache
    it is the figure drawn anew, stored once, and another document is another figure."""
    from pipeline.report.inputs import StoredRobust
    from pipeline.report.sections import robust as robust_section
    from pipeline.stability.robust import RobustResult, report_section

    doc = json.loads((REPO / "generated" / "robust.json").read_text())
    stored = StoredRobust(RobustResult(doc, cached=True), True)
    cache = FigureCache(tmp_path)
    data, figs = robust_section.section(stored, cache)
    again = robust_section.section(stored, cache)[1]
    drawn = report_section(doc)
    assert figs["robust"] == again["robust"] == drawn[1]
    assert {k: data[k] for k in drawn[0]} == drawn[0]
    assert len(list((tmp_path / figures.FIGURE_KIND).glob("*.png"))) == 1
    other = dict(doc, walk_probability=[0.5 * p for p in doc["walk_probability"]])
    moved = robust_section.section(StoredRobust(RobustResult(other, cached=True), True), cache)
    assert moved[1]["robust"] != figs["robust"]
    assert len(list((tmp_path / figures.FIGURE_KIND).glob("*.png"))) == 2


def test_compiled_templates_are_read_back_and_a_torn_one_is_a_miss(tmp_path, monkeypatch):
    import jinja2

    from pipeline.core.store import CACHE_ENV
    from pipeline.report import render

    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    first = render._env(False).get_template("head.html.j2")
    cached = list((tmp_path / render.TEMPLATE_KIND).glob("*.cache"))
    assert len(cached) == 1

    def refuse(self, *a, **k):
        raise AssertionError("compiled again")
    with monkeypatch.context() as m:
        m.setattr(jinja2.Environment, "compile", refuse)
        again = render._env(False).get_template("head.html.j2")
    ctx = {"d": {"title": "t"}, "csp": "default-src 'none'"}
    assert again.render(**ctx) == first.render(**ctx)
    cached[0].write_bytes(cached[0].read_bytes()[:20])           # torn: compiled again
    assert render._env(False).get_template("head.html.j2").render(**ctx) == first.render(**ctx)
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "file"))
    (tmp_path / "file").write_text("not a folder")                # unusable: no cache
    assert render._env(False).bytecode_cache is None
