"""Section 6, will the printed robot walk: ``robust.json`` as ``pdw robust`` stored it (the
probability of walking per incline under the BOM's tolerances, the weigh-first list), with
its freshness (never computed here)."""

from __future__ import annotations

from pipeline.report.figures import NO_FIGURE_CACHE, FigureCache
from pipeline.report.fmt import na
from pipeline.report.inputs import NotAvailable, StoredRobust
from pipeline.stability.robust import ROBUST_FILE, report_data, result_doc, robust_figure_bytes


def section(stored: StoredRobust | NotAvailable, figures: FigureCache = NO_FIGURE_CACHE
            ) -> tuple[dict, dict[str, bytes]]:
    """(data; figure ``robust``, read from ``figures`` when the document did not change)."""
    if isinstance(stored, NotAvailable):
        return {"available": False, "status": na(stored.reason)}, {}
    data = report_data(stored.result)
    png = figures.figure(robust_figure_bytes, result_doc(stored.result))
    status = (f"{ROBUST_FILE} ({data['samples']} samples, seed {data['seed']})"
              + ("" if stored.fresh else " is stale: the design or its tolerances changed "
                 "since it was computed (run `pdw robust`)"))
    return {**data, "fresh": stored.fresh, "status": status, "figure": "robust"}, {"robust": png}
