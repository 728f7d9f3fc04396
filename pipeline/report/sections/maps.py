"""Section 5, stability: the stored maps (fresh, stale or missing; never computed here)
and the margins of the gate (from a fresh map, or the gate's bisection)."""

from __future__ import annotations

from typing import Sequence

from pipeline.report.plots import margins_figure
from pipeline.stability.envelope import CheckReport, StoredMap
from pipeline.stability.plots import map_figure_bytes


def section(maps: Sequence[StoredMap], check: CheckReport, required_deg: Sequence[float]
            ) -> tuple[dict, dict[str, bytes]]:
    """(data: status, margins, entries, the design column's walking range; figures)."""
    figs: dict[str, bytes] = {}
    entries = []
    for m in maps:
        e = {"name": m.name, "fresh": m.fresh, "source": m.source, "figure": None}
        if m.result is not None:
            e.update(figure=f"map_{m.name}", cells_walk=m.cells_walk, cells=m.cells)
            figs[e["figure"]] = m.png if m.png is not None else \
                map_figure_bytes(m.result, tuple(required_deg))
        entries.append(e)
    n_fresh = sum(1 for m in maps if m.fresh)
    n_stale = sum(1 for m in maps if m.fresh is False)
    n_missing = sum(1 for m in maps if m.fresh is None)
    status = (f"{n_fresh} fresh, {n_stale} stale (computed for another design: run `pdw maps`),"
              f" {n_missing} missing of {len(maps)} maps")
    margins = [m.to_dict() for m in check.margins]
    if margins:
        figs["margins"] = margins_figure(margins)
    centre = 0.5 * (min(required_deg) + max(required_deg))
    first = next((m for m in maps if m.fresh and m.result is not None), None)
    rng = None if first is None else first.design_range_deg(centre)
    return {"status": status, "margins": margins, "entries": entries, "n_fresh": n_fresh,
            "n_stale": n_stale, "n_missing": n_missing,
            "design_range_deg": None if rng is None else list(rng),
            "design_range_map": None if first is None else first.name}, figs
