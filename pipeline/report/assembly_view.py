"""The report's interactive 3D view: the committed three.js bundle
(``pipeline/report/viewer/viewer.bundle.js``, rebuilt by ``make viewer`` from the pinned
``package-lock.json``; its sha256 is in ``viewer/manifest.json``) and the page's content
security policy, which lets the inline script, styles and data images run and blocks every
request.

The page embeds the bundle inline and the GLB as base64 in a
``<script type="application/x-pdw-glb-base64" data-viewer="ID">`` element; the bundle
draws every such GLB into the element ``ID`` (see ``viewer/src/viewer.js``). Nothing is
fetched: the report opens offline, and rendering needs no npm (only Python reads the
bundle).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from pipeline.core.errors import PdwError

VIEWER_DIR = Path(__file__).with_name("viewer")
BUNDLE_FILE = VIEWER_DIR / "viewer.bundle.js"
MANIFEST_FILE = VIEWER_DIR / "manifest.json"
GLB_SCRIPT_TYPE = "application/x-pdw-glb-base64"
# every request is refused: scripts and styles only inline, images only data: URIs
CSP = ("default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
       "img-src data: blob:; base-uri 'none'; form-action 'none'")
# URIs in the bundle that are identifiers, never fetched (three.js creates its canvas with
# document.createElementNS of the XHTML namespace)
NAMESPACE_URIS = ("http://www.w3.org/1999/xhtml",)


class ViewerBundleError(PdwError):
    """The committed viewer bundle is missing or differs from its manifest."""


def manifest() -> dict:
    """``viewer/manifest.json``: the bundle's sha256 and byte count, the three.js and
    esbuild versions it was built with."""
    return json.loads(MANIFEST_FILE.read_text())


def bundle_js() -> str:
    """The viewer bundle's text, checked against the manifest's sha256.

    Raises
    ------
    ViewerBundleError
        The bundle is missing, or its bytes are not the ones the manifest names (rebuild
        with ``make viewer``).
    """
    try:
        data = BUNDLE_FILE.read_bytes()
        want = manifest()["sha256"]
    except (OSError, ValueError, KeyError) as e:
        raise ViewerBundleError(f"{BUNDLE_FILE.name} or {MANIFEST_FILE.name} unreadable "
                                f"({type(e).__name__}: {e}); run `make viewer`") from None
    got = hashlib.sha256(data).hexdigest()
    if got != want:
        raise ViewerBundleError(f"{BUNDLE_FILE.name}: sha256 {got} is not the manifest's "
                                f"{want}; run `make viewer`")
    text = data.decode("utf-8")
    if "</script" in text.lower():
        raise ViewerBundleError(f"{BUNDLE_FILE.name} contains '</script' and cannot be "
                                "inlined")
    return text


__all__ = ["BUNDLE_FILE", "CSP", "GLB_SCRIPT_TYPE", "MANIFEST_FILE", "NAMESPACE_URIS",
           "ViewerBundleError", "bundle_js", "manifest"]
