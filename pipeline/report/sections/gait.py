"""Section 5 (continued): the design's gait against incline and the recorded walks, from
:func:`pipeline.stability.sweep.gait_sweep` (computed before the report)."""

from __future__ import annotations

from pipeline.report.fmt import na
from pipeline.report.inputs import NotAvailable, RenderedGait
from pipeline.report.plots import gait_vs_incline_figure, walk_figure
from pipeline.stability.sweep import GaitSweep


def rendered(sweep: GaitSweep | NotAvailable) -> RenderedGait:
    """:func:`section` of ``sweep``, kept as a :class:`RenderedGait`."""
    return RenderedGait(*section(sweep))


def _walk_status(walk) -> str:
    return (f"{walk.n_steps} steps from the fixed point, "
            f"{'survived' if walk.survived else walk.outcome.value}")


def section(sweep: GaitSweep | RenderedGait | NotAvailable) -> tuple[dict, dict[str, bytes]]:
    """(data: status, rows, walks, range; figures)."""
    if isinstance(sweep, RenderedGait):
        return sweep.data, sweep.figures
    if isinstance(sweep, NotAvailable):
        return {"status": na(sweep.reason), "rows": [], "walks": [], "range_deg": None}, {}
    if not sweep.found:
        return {"status": na("no period-one gait of the design found near the required "
                             "inclines"), "rows": [], "walks": [], "range_deg": None}, {}
    rows = [{"incline_deg": r.incline_deg,
             "label": None if r.outcome is None else r.outcome.value, "walks": r.walks,
             "step_length_m": r.step_length_m, "speed_m_s": r.speed_m_s,
             "step_period_s": r.step_period_s, "max_abs_eigenvalue": r.max_abs_eigenvalue}
            for r in sweep.rows]
    figs = {"gait_vs_incline": gait_vs_incline_figure(rows, sweep.required_deg)}
    walks = []
    for k, rw in enumerate(sweep.walks):
        entry = {"incline_deg": rw.incline_deg, "figure": None}
        if rw.walk is None:
            entry["status"] = na("no period-one gait at this incline")
        else:
            entry["status"] = _walk_status(rw.walk)
            if rw.walk.trajectories:
                key = f"walk_{k}"
                figs[key] = walk_figure(sweep.model, rw.walk,
                                        f"design at {rw.incline_deg:.2f} deg: "
                                        f"{rw.walk.n_steps} steps from the period-one fixed point")
                entry["figure"] = key
        walks.append(entry)
    n_ok = sum(r["walks"] for r in rows)
    rng = sweep.range_deg
    return {"status": f"{n_ok}/{len(rows)} inclines walk (spacing {sweep.step_deg:g} deg, "
                      f"{sweep.required_step_deg:g} deg on the required inclines; "
                      f"each gait confirmed by a {sweep.confirm_steps}-step walk)",
            "rows": rows, "walks": walks,
            "range_deg": None if rng is None else list(rng)}, figs
