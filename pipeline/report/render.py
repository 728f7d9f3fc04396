"""The design report: ``report.html`` (self-contained, images inline as base64 PNG),
``report.md`` (the same numbers as text tables) and ``report_data.json`` (the flat values
the next report compares with), rendered from the jinja2 templates in
``pipeline/report/templates/`` (autoescaped).

The report renders results computed elsewhere (:class:`pipeline.report.inputs.ReportInputs`:
the design, the gate's verdict, the gait sweep, the stored maps, 3D comparison and stress
results); it computes none of them. Each section is a module of
:mod:`pipeline.report.sections`; a section whose input is missing says
"not available: <why>". Units: SI in the data; the tables show the unit of every quantity
(masses in g in the BOM). There is no clock, host or path in the output: the same inputs
give byte-identical files.
"""

from __future__ import annotations

import base64
import pickle
from dataclasses import dataclass, field
from pathlib import Path

import jinja2

from pipeline.core.atomic import dumps_json
from pipeline.core.outputs import OutputSet
from pipeline.core.store import Store
from pipeline.report.fmt import fmt, md_text, passed_word
from pipeline.report.inputs import DATA_FILE, DATA_VERSION, ReportInputs
from pipeline.report.assembly_view import CSP, bundle_js
from pipeline.report.sections import (assembly, bom, changes, disturbance, gait, maps, params,
                                      parts, provenance, robust, stress, threed, verdict)

TEMPLATES = Path(__file__).with_name("templates")
TEMPLATE_KIND = "templates"   # the store kind of the compiled templates
HTML_FILE, MD_FILE = "report.html", "report.md"
ASSEMBLY_PNG = "report_assembly.png"   # the assembly picture report.md shows
TITLE = "pdw design report"
SECTIONS = ("verdict", "changes", "bom", "segments", "stability", "robust", "disturbance",
            "threed", "stress", "parts", "provenance")
SECTION_TITLES = {"verdict": "1. Verdict", "changes": "2. What changed since the previous build",
                  "bom": "3. Bill of materials", "segments": "4. Segments and model parameters",
                  "stability": "5. Stability",
                  "robust": "6. Will the printed robot walk? (tolerances of the BOM)",
                  "disturbance": "7. Disturbance robustness (steps, pushes, rough floor)",
                  "threed": "8. 3D check (MuJoCo) against the planar model",
                  "stress": "9. Stress", "parts": "10. Parts", "assembly": "11. Assembly",
                  "provenance": "12. Provenance"}


@dataclass
class Report:
    """The sections' data (JSON-able), the figures (key → PNG bytes), the rendered text and
    the paths written."""

    data: dict
    figures: dict[str, bytes] = field(default_factory=dict)
    html: str = ""
    md: str = ""
    paths: tuple[Path, ...] = ()


def collect(inputs: ReportInputs) -> Report:
    """Every section's data and figures from ``inputs`` (nothing is computed here)."""
    design, check = inputs.design, inputs.check
    required = tuple(sorted(design.bom.targets.walk_incline_deg))
    figs: dict[str, bytes] = {}

    def add(result):
        data, f = result
        figs.update(f)
        return data

    data: dict = {"title": TITLE, "sections": SECTION_TITLES,
                  "stale_generated": list(inputs.stale_generated)}
    data["bom"] = add(bom.section(design))
    data.update(add(params.section(design, check, inputs.figures)))
    data["maps"] = add(maps.section(inputs.maps, check, required))
    data["gait"] = add(gait.section(inputs.sweep))
    data["robust"] = add(robust.section(inputs.robust, inputs.figures))
    data["disturbance"] = add(disturbance.section(inputs.disturbance))
    data["threed"] = add(threed.section(inputs.comparison))
    data["stress"] = add(stress.section(inputs.stress))
    data["parts"] = add(parts.section(design, inputs.thumbnails, inputs.figures))
    data["assembly"] = add(assembly.section(inputs.assembly, inputs.figures))
    data["verdict"] = verdict.section(check, design.bom.targets, data["params"], data["gait"],
                                      data["maps"], data["threed"], inputs.release,
                                      inputs.checked)
    data["values"] = {**changes.values(design, check, inputs.stress),
                      **disturbance.values(inputs.disturbance)}
    data["changes"] = changes.section(data["values"], inputs.previous)
    data["provenance"] = provenance.section(inputs.provenance)
    return Report(data, figs)


class _TemplateCache(jinja2.FileSystemBytecodeCache):
    """The compiled templates, kept between runs in the store (the ``templates`` kind of
    :class:`pipeline.core.store.Store`; jinja2 keys each by its source's checksum, so an
    edited template is compiled again): compiling them takes longer than rendering the
    report. A cache that cannot be read or written is skipped."""

    def load_bytecode(self, bucket) -> None:
        try:
            super().load_bytecode(bucket)
        except (OSError, EOFError, ValueError, pickle.UnpicklingError):
            bucket.reset()      # unreadable: a miss, compiled again

    def dump_bytecode(self, bucket) -> None:
        try:
            super().dump_bytecode(bucket)
        except OSError:
            pass


def _template_cache() -> jinja2.BytecodeCache | None:
    folder = Store(TEMPLATE_KIND).dir
    if folder is None:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return _TemplateCache(str(folder))


def _env(markdown: bool) -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)),
                             autoescape=not markdown, undefined=jinja2.StrictUndefined,
                             trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True,
                             bytecode_cache=_template_cache())
    env.filters["f"] = fmt
    env.filters["word"] = passed_word
    if markdown:
        env.filters["cell"] = lambda s: str(s).replace("|", "\\|").replace("\n", " ")
        env.filters["text"] = md_text
    return env


def render(report: Report) -> Report:
    """Fill ``report.html`` and ``report.md`` from the data and figures."""
    uris = {k: "data:image/png;base64," + base64.b64encode(v).decode("ascii")
            for k, v in report.figures.items()}
    ctx = dict(d=report.data, img=uris, sections=SECTION_TITLES, csp=CSP,
               assembly_png=ASSEMBLY_PNG,
               viewer_js=bundle_js() if report.data["assembly"]["available"] else "")
    report.html = _env(False).get_template("report.html.j2").render(**ctx)
    report.md = _env(True).get_template("report.md.j2").render(**ctx)
    return report


def assembly_page(data: dict, figures: dict[str, bytes]) -> str:
    """A page holding the assembly section alone (``data``, ``figures``: the result of
    :func:`pipeline.report.sections.assembly.section`), rendered by the report's own
    templates with its head and content security policy (for a look, or a browser test)."""
    uris = {k: "data:image/png;base64," + base64.b64encode(v).decode("ascii")
            for k, v in figures.items()}
    ctx = dict(d={"title": "pdw assembly", "assembly": data}, img=uris,
               sections=SECTION_TITLES, csp=CSP,
               viewer_js=bundle_js() if data["available"] else "")
    return _env(False).get_template("assembly_page.html.j2").render(**ctx)


def snapshot(report: Report) -> str:
    """``report_data.json``: the flat values the next report compares with."""
    return dumps_json({"version": DATA_VERSION,
                       "note": "numbers of the last `pdw report` (the next one diffs against "
                               "them); generated, do not edit", "values": report.data["values"]})


def write_report(inputs: ReportInputs, out_dir: Path) -> Report:
    """Collect, render and write report.html, report.md, report_data.json and (when there
    is an assembly model) the assembly picture report.md shows, in ``out_dir``, as one
    transaction."""
    rep = render(collect(inputs))
    out = Path(out_dir)
    rep.paths = (out / HTML_FILE, out / MD_FILE, out / DATA_FILE)
    outputs = OutputSet(out)
    for name, text in zip((HTML_FILE, MD_FILE, DATA_FILE), (rep.html, rep.md, snapshot(rep))):
        outputs.put_text(name, text)
    if assembly.FIGURE in rep.figures:
        outputs.put_bytes(ASSEMBLY_PNG, rep.figures[assembly.FIGURE])
        rep.paths += (out / ASSEMBLY_PNG,)
    outputs.commit()
    return rep


__all__ = ["ASSEMBLY_PNG", "HTML_FILE", "MD_FILE", "Report", "SECTIONS", "SECTION_TITLES", "collect", "render",
           "snapshot", "write_report", "assembly_page"]
