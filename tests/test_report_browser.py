"""The report in a real browser: headless Chromium (skipped when not installed, a failure under .ci/run) loads
report.html offline without console errors, every section and image is there, and a
screenshot is saved as generated/report_screenshot.png."""

from __future__ import annotations

import base64
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from pipeline.report.inputs import NotAvailable, Provenance, ReportInputs, read_robust
from pipeline.report.render import SECTIONS, write_report
from pipeline.stability.envelope import (FirstHit, StoredMaps, check_design, stored_maps,
                                         stress_row)
from pipeline.stability.maps import MapCache, MapOptions

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         "--enable-logging=stderr", "--v=0"]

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
            if "CONSOLE" in l and re.search(r"error|failed|uncaught", l, re.I)
            or "Failed to load resource" in l]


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
        robust=read_robust(built, REPO / "generated", REPO / "bom"))
    rep = write_report(inputs, out)
    html = out / "report.html"
    # self-contained: no external resource at all
    assert not re.search(r'(src|href)="(?!data:|#)', rep.html)
    srcs = re.findall(r'<img src="data:image/png;base64,([^"]+)"', rep.html)
    assert len(srcs) == len(rep.figures) > 0
    for s in srcs:
        assert base64.b64decode(s)[:8] == b"\x89PNG\r\n\x1a\n"
    r = _chromium(["--dump-dom", html.as_uri()], tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    dom = r.stdout
    for sec in SECTIONS:
        assert f'id="{sec}"' in dom, f"section {sec} missing in the rendered page"
    assert dom.count("<img ") == len(srcs)
    # the probability-of-walking section with its figure, table and weigh-first list
    assert 'id="robust-table"' in dom and 'id="weigh-first"' in dom and "robust" in rep.figures
    assert not _console_errors(r.stderr), _console_errors(r.stderr)
    shot = tmp_path / "shot.png"
    r = _chromium(["--window-size=1280,4000", "--hide-scrollbars", f"--screenshot={shot}",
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
