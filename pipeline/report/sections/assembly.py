"""Section 10, the assembly: the assembled robot in an interactive 3D view (HTML: the GLB
embedded as base64, drawn by the inline viewer bundle of
:mod:`pipeline.report.assembly_view`), a static side and 3/4 view (PNG, through the
figure cache, also the Markdown report's picture) and the assembly's check tables as
given (:class:`pipeline.report.inputs.ReportTable`)."""

from __future__ import annotations

import base64
import json
import struct

from pipeline.report.figures import NO_FIGURE_CACHE, FigureCache
from pipeline.report.fmt import na
from pipeline.report.inputs import AssemblyInputs, NotAvailable, ReportTable
from pipeline.report.plots import assembly_figure

FIGURE = "assembly"
VIEWER_ID = "assembly-viewer"
GLB_MAGIC = b"glTF"


def glb_nodes(glb: bytes) -> list[dict]:
    """The named nodes of a binary glTF's JSON chunk with their extras (``name``,
    ``extras``), in file order.

    Raises
    ------
    ValueError
        ``glb`` is not a binary glTF 2.0.
    """
    if len(glb) < 20 or glb[:4] != GLB_MAGIC or struct.unpack_from("<I", glb, 4)[0] != 2:
        raise ValueError("not a binary glTF 2.0 (GLB) file")
    length, kind = struct.unpack_from("<II", glb, 12)
    if kind != 0x4E4F534A:  # "JSON"
        raise ValueError("the GLB's first chunk is not JSON")
    doc = json.loads(glb[20:20 + length])
    return [{"name": n["name"], "extras": n.get("extras") or {}}
            for n in doc.get("nodes", []) if "name" in n and "mesh" in n]


def table_data(t: ReportTable) -> dict:
    """A :class:`ReportTable` as the templates show it (rows as lists in column order)."""
    return {"key": t.key, "title": t.title, "note": t.note, "columns": list(t.columns),
            "rows": [[r.get(c) for c in t.columns] for r in t.rows]}


def figure(glb: bytes, figures: FigureCache = NO_FIGURE_CACHE) -> bytes:
    """The section's picture (PNG) of the assembled robot of ``glb``, through ``figures``
    (drawn ahead into the cache by ``pdw parts --report`` while the gate runs)."""
    return figures.figure(assembly_figure, glb)


def section(inputs: AssemblyInputs, figures: FigureCache = NO_FIGURE_CACHE
            ) -> tuple[dict, dict[str, bytes]]:
    """(data; figure ``assembly``, through ``figures``). ``data["glb_base64"]`` is the GLB
    for the page (None when there is none)."""
    tables = [table_data(t) for t in inputs.tables]
    base = {"available": False, "glb_base64": None, "figure": None, "viewer_id": VIEWER_ID,
            "pose": inputs.pose, "tables": tables, "nodes": 0, "glb_kib": None}
    if isinstance(inputs.glb, NotAvailable):
        return {**base, "status": na(inputs.glb.reason)}, {}
    glb = bytes(inputs.glb)
    try:
        nodes = glb_nodes(glb)
    except ValueError as e:
        return {**base, "status": na(f"the assembly model is unreadable: {e}")}, {}
    figs = {FIGURE: figure(glb, figures)}
    pose = f" ({inputs.pose})" if inputs.pose else ""
    return {**base, "available": True, "figure": FIGURE, "nodes": len(nodes),
            "glb_kib": len(glb) / 1024,
            "glb_base64": base64.b64encode(glb).decode("ascii"),
            "status": f"the assembled robot{pose}: {len(nodes)} placed parts"}, figs
