"""Plots of forward walks (matplotlib, Agg backend): time series of the leg angles and
rates, limit cycles (angle vs rate) and hip velocity, like the thesis's figures 5-4 … 5-39.

A model may provide ``leg_angles(traj) -> {label: (angle (n,), rate (n,))}`` with labels
``"stance ..."``/``"swing ..."`` (the slots of that step); the plot then follows each
physical leg (outer/inner) across steps. Otherwise the model's coordinates are plotted
per slot. ``hip_velocity(traj[, slope]) -> (n, 2)`` adds the hip-velocity panel.
"""

from __future__ import annotations

import inspect
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pipeline.dynamics.gait import Walk  # noqa: E402


# Kneed trajectory coordinates (pipeline.dynamics.kneed): hip position in the slope frame,
# slot 1 = stance leg, slot 2 = swing leg; thigh angles absolute, knee angles relative.
KNEED_NAMES = ("xH", "yH", "theta_1U", "theta_1K", "theta_2U", "theta_2K")


def _kneed_series(tr, stance: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Thigh and absolute shank (thigh + knee) angles and rates per physical leg."""
    idx = {n: i for i, n in enumerate(tr.names)}
    other = "inner" if stance == "outer" else "outer"
    out = {}
    for slot, leg in (("1", stance), ("2", other)):
        u, k = idx[f"theta_{slot}U"], idx[f"theta_{slot}K"]
        out[f"{leg} thigh"] = (tr.q[:, u], tr.qd[:, u])
        out[f"{leg} shank"] = (tr.q[:, u] + tr.q[:, k], tr.qd[:, u] + tr.qd[:, k])
    return out


def leg_series(model, walk: Walk) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """{series label: (t (n,), angle (n,), rate (n,))} over the walk, NaN-separated between
    steps so lines break at heel strikes."""
    out: dict[str, list[list[np.ndarray]]] = {}
    has_legs = hasattr(model, "leg_angles")
    for stance, tr in zip(walk.stance, walk.trajectories):
        if has_legs:
            other = "inner" if stance == "outer" else "outer"
            series = {}
            for label, (a, r) in model.leg_angles(tr).items():
                slot, _, what = label.partition(" ")
                leg = stance if slot == "stance" else other
                series[f"{leg} {what}".strip()] = (a, r)
        elif set(KNEED_NAMES) <= set(tr.names):
            series = _kneed_series(tr, stance)
        else:
            series = {n: (tr.q[:, i], tr.qd[:, i]) for i, n in enumerate(tr.names)}
        for label, (a, r) in series.items():
            acc = out.setdefault(label, [[], [], []])
            acc[0] += [tr.t, np.array([np.nan])]
            acc[1] += [a, np.array([np.nan])]
            acc[2] += [r, np.array([np.nan])]
    return {k: tuple(np.concatenate(v) for v in vals) for k, vals in out.items()}


def hip_velocity(model, walk: Walk):
    """``(t (n,), v (n, 2))`` over the walk: time and hip velocity (along, normal to the
    slope) in the model's units (s, m/s), NaN-separated between steps; from the
    trajectories' xH, yH rates, else the model's ``hip_velocity``; None without either."""
    if walk.trajectories and {"xH", "yH"} <= set(walk.trajectories[0].names):
        ix = walk.trajectories[0].names.index("xH")
        iy = walk.trajectories[0].names.index("yH")
        ts, vs = [], []
        for tr in walk.trajectories:
            ts += [tr.t, np.array([np.nan])]
            vs += [tr.qd[:, [ix, iy]], np.full((1, 2), np.nan)]
        return np.concatenate(ts), np.concatenate(vs)
    f = getattr(model, "hip_velocity", None)
    if f is None or not walk.trajectories:
        return None
    takes_slope = "slope" in inspect.signature(f).parameters
    ts, vs = [], []
    for tr in walk.trajectories:
        v = f(tr, walk.slope) if takes_slope else f(tr)
        ts += [tr.t, np.array([np.nan])]
        vs += [v, np.full((1, 2), np.nan)]
    return np.concatenate(ts), np.concatenate(vs)


def plot_walk(model, walk: Walk, path: Path | str, *, title: str = "") -> Path:
    """Write a 2×2 figure (angles, rates, limit cycles, hip velocity) of ``walk`` to ``path``."""
    if not walk.trajectories:
        raise ValueError("the walk has no recorded trajectories (run it with record=True)")
    tu = getattr(model, "time_unit", "s")
    lu = getattr(model, "length_unit", "m")
    t_label = "time [s]" if tu == "s" else "time [√(l/g)]"
    rate_unit = "rad/s" if tu == "s" else "rad per √(l/g)"
    v_unit = "m/s" if (tu, lu) == ("s", "m") else "leg lengths per √(l/g)"
    series = leg_series(model, walk)
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    ax_a, ax_r, ax_c, ax_v = axes.ravel()
    for label, (t, a, r) in series.items():
        ax_a.plot(t, a, label=label)
        ax_r.plot(t, r, label=label)
        ax_c.plot(a, r, label=label)
    ax_a.set(xlabel=t_label, ylabel="angle [rad]", title="angles")
    ax_r.set(xlabel=t_label, ylabel=f"angular rate [{rate_unit}]", title="angular rates")
    ax_c.set(xlabel="angle [rad]", ylabel=f"angular rate [{rate_unit}]", title="limit cycles")
    hv = hip_velocity(model, walk)
    if hv is not None:
        t, v = hv
        ax_v.plot(t, v[:, 0], label="along slope")
        ax_v.plot(t, v[:, 1], label="normal to slope")
        ax_v.set(xlabel=t_label, ylabel=f"hip velocity [{v_unit}]", title="hip velocity")
        ax_v.legend(fontsize="small")
    else:
        ax_v.set_axis_off()
    for ax in (ax_a, ax_r, ax_c):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    ax_v.grid(True, alpha=0.3)
    fig.suptitle(title or f"{walk.n_steps} steps, outcome {walk.outcome.value}")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["hip_velocity", "leg_series", "plot_walk"]
