"""The report in a real browser: headless Chromium (skipped when not installed, a failure under .ci/run) loads
report.html offline without console errors, every section and image is there, the 3D
assembly view draws its model with WebGL (software rendering: SwiftShader), a request the
page's content security policy blocks is caught, and a screenshot is saved as
generated/report_screenshot.png."""

from __future__ import annotations

import base64
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from PIL import Image

from pipeline.assembly.scene import assembly_glb
from pipeline.report.inputs import (AssemblyInputs, NotAvailable, Provenance, ReportInputs,
                                    ReportTable, read_robust)
from pipeline.report.render import SECTIONS, assembly_page, write_report
from pipeline.report.sections import assembly
from pipeline.stability.envelope import (FirstHit, StoredMaps, check_design, stored_maps,
                                         stress_row)
from pipeline.stability.maps import MapCache, MapOptions

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         "--enable-logging=stderr", "--v=0",
         # WebGL without a GPU: SwiftShader, Chromium's software renderer
         "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
# lets the page's scripts (the GLB parse, the first frame) run before the DOM is dumped
SETTLE = "--virtual-time-budget=15000"

# .ci/run sets PDW_REQUIRE_BROWSER=1: there a missing chromium fails the test, not skips it.
BROWSER_REQUIRED = os.environ.get("PDW_REQUIRE_BROWSER") == "1"

pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(CHROMIUM is None and not BROWSER_REQUIRED,
                                 reason="chromium is not installed")]


@pytest.fixture(autouse=True)
def _chromium_installed():
    if CHROMIUM is None:
        pytest.fail("PDW_REQUIRE_BROWSER=1 but neither chromium nor chromium-browser is on "
                    "PATH: install Debian's chromium package", pytrace=False)


def _chromium(args, tmp_path, timeout=120):
    prof = tmp_path / "chromium-profile"
    return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={prof}", *args],
                          capture_output=True, text=True, timeout=timeout)


def _console_errors(stderr: str) -> list[str]:
    return [l for l in stderr.splitlines()
            if "CONSOLE" in l and re.search(r"error|failed|uncaught|refused to|"
                                        r"violates the following content security", l, re.I)
            or "Failed to load resource" in l]


def _viewer_state(dom: str) -> dict[str, str]:
    """The assembly viewer's data attributes (state, meshes, lit-pixels, error)."""
    m = re.search(r'<div id="assembly-viewer"([^>]*)>', dom)
    assert m, "no assembly viewer in the page"
    return dict(re.findall(r'data-([a-z-]+)="([^"]*)"', m.group(1)))


def _coloured_pixels(png: Path) -> int:
    """Pixels of a screenshot in the parts' colours (saturated: text and background are
    grey)."""
    px = np.asarray(Image.open(png).convert("RGB"), dtype=int)
    return int(np.count_nonzero(px.max(axis=2) - px.min(axis=2) > 60))


@pytest.mark.slow
def test_report_renders_in_chromium(built, tmp_path):
    maps_dir = REPO / "generated" / "maps"
    check = check_design(built.walker, built.bom.targets,
                         cache=FirstHit(StoredMaps(maps_dir / "maps.json")), only=["k", "d"],
                         stress=stress_row("min SF 2.5", ">= 2", True))
    out = tmp_path / "generated"
    inputs = ReportInputs(
        design=built, check=check,
        maps=stored_maps(built.walker, built.bom.targets, MapOptions(), MapCache(None), maps_dir),
        sweep=NotAvailable("gait section disabled (--no-gait)"),
        comparison=NotAvailable("no compare3d.json"), stress=NotAvailable("no stress.json"),
        previous=NotAvailable("no previous report"),
        provenance=Provenance((("bom", "0" * 64),), "1" * 64, {"python": "3"}),
        robust=read_robust(built, REPO / "generated", REPO / "bom"),
        assembly=AssemblyInputs(assembly_glb(built), "mid-swing"))
    rep = write_report(inputs, out)
    html = out / "report.html"
    # self-contained: no external resource at all
    assert not re.search(r'(src|href)="(?!data:|#)', rep.html)
    srcs = re.findall(r'<img src="data:image/png;base64,([^"]+)"', rep.html)
    assert len(srcs) == len(rep.figures) > 0
    for s in srcs:
        assert base64.b64decode(s)[:8] == b"\x89PNG\r\n\x1a\n"
    r = _chromium([SETTLE, "--dump-dom", html.as_uri()], tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    dom = r.stdout
    state = _viewer_state(dom)
    assert state.get("state") == "rendered", state
    for sec in SECTIONS:
        assert f'id="{sec}"' in dom, f"section {sec} missing in the rendered page"
    assert dom.count("<img ") == len(srcs)
    # the probability-of-walking section with its figure, table and weigh-first list
    assert 'id="robust-table"' in dom and 'id="weigh-first"' in dom and "robust" in rep.figures
    assert not _console_errors(r.stderr), _console_errors(r.stderr)
    shot = tmp_path / "shot.png"
    r = _chromium([SETTLE, "--window-size=1280,4000", "--hide-scrollbars", f"--screenshot={shot}",
                   html.as_uri()], tmp_path)
    assert r.returncode == 0 and shot.is_file() and shot.stat().st_size > 10_000
    assert not _console_errors(r.stderr), _console_errors(r.stderr)
    (REPO / "generated").mkdir(exist_ok=True)
    shutil.copyfile(shot, REPO / "generated" / "report_screenshot.png")


def test_console_errors_are_detected(tmp_path):
    """The detector itself: a page that logs an error and loads a missing image fails."""
    page = tmp_path / "bad.html"
    page.write_text('<html><body><img src="missing.png" alt="x" '
                    'onerror="console.error(\'image failed to load: x\')"></body></html>')
    r = _chromium(["--dump-dom", page.as_uri()], tmp_path)
    assert _console_errors(r.stderr)


@pytest.mark.slow
def test_assembly_view_draws_the_robot(built, tmp_path):
    """The assembly section's page (the report's templates, head and CSP) with the design's
    GLB: WebGL draws every part (pixels differ from the background, in the page and on a
    screenshot), no console error, no request."""
    glb = assembly_glb(built)
    table = ReportTable("pairs", "Interference pairs", ("part A", "part B", "overlap [mm3]"),
                        ({"part A": "a", "part B": "b", "overlap [mm3]": 0.5},))
    data, figs = assembly.section(AssemblyInputs(glb, "mid-swing", (table,)))
    page = tmp_path / "assembly.html"
    page.write_text(assembly_page(data, figs))
    assert not re.search(r'(src|href)="(?!data:|#)', page.read_text())
    r = _chromium([SETTLE, "--window-size=1100,800", "--dump-dom", page.as_uri()], tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    state = _viewer_state(r.stdout)
    assert state.get("state") == "rendered", state
    assert int(state["meshes"]) == len(assembly.glb_nodes(glb)) > 100
    # the first frame: a good share of the 960 x 600 canvas is robot, not background
    assert 10_000 < int(state["lit-pixels"]) < 0.5 * 960 * 600, state
    assert 'id="assembly-pairs"' in r.stdout
    assert not _console_errors(r.stderr), _console_errors(r.stderr)
    shot = tmp_path / "assembly.png"
    r = _chromium([SETTLE, "--window-size=1100,800", "--hide-scrollbars",
                   f"--screenshot={shot}", page.as_uri()], tmp_path)
    assert r.returncode == 0 and shot.is_file()
    assert _coloured_pixels(shot) > 10_000
    assert not _console_errors(r.stderr), _console_errors(r.stderr)


def test_blocked_request_is_detected(tmp_path):
    """The page's content security policy refuses a request and Chromium logs it, so the
    console check above would catch one."""
    data, figs = assembly.section(AssemblyInputs(NotAvailable("none")))
    html = assembly_page(data, figs).replace(
        "</body>", '<img src="http://127.0.0.1:9/x.png" alt="x"></body>')
    page = tmp_path / "blocked.html"
    page.write_text(html)
    r = _chromium(["--dump-dom", page.as_uri()], tmp_path)
    assert any("Content Security Policy" in l and "127.0.0.1:9" in l
               for l in _console_errors(r.stderr)), \
        r.stderr[-2000:]
