"""PNG figures of stability maps (matplotlib, Agg backend).

Left panel: green = walks, red = does not walk (any failure label); right panel: max |λ|
of the period-one gait (grey where there is none), with the |λ| = 1 contour. The design
value is a blue diamond (at the middle of the required incline interval) on a dashed blue
line; the thesis nominal a black star on a dotted line; the required incline interval is
shaded.
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

from pipeline.stability.maps import MapResult  # noqa: E402


def _edges(v: np.ndarray) -> np.ndarray:
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def map_figure_bytes(result: MapResult, walk_incline_deg: tuple[float, float] | None = None,
                     title: str | None = None) -> bytes:
    """The map's PNG as bytes (deterministic metadata)."""
    a = result.axis
    x = np.asarray(a.values, dtype=float)
    y = np.degrees(np.asarray(result.slopes, dtype=float))
    walk = result.walk_mask().T.astype(float)          # (n_slope, n_param)
    lam = result.metric("max_abs_eigenvalue").T
    xe, ye = _edges(x), _edges(y)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True, constrained_layout=True)
    ax = axes[0]
    ax.pcolormesh(xe, ye, walk, cmap=ListedColormap(["#d62728", "#2ca02c"]), vmin=0, vmax=1,
                  shading="flat")
    ax.set_title("walks (green) / falls (red)")
    ax2 = axes[1]
    m = ax2.pcolormesh(xe, ye, np.ma.masked_invalid(lam), cmap="viridis",
                       vmin=0.0, vmax=max(1.2, float(np.nanmax(lam)) if np.isfinite(lam).any()
                                          else 1.2), shading="flat")
    ax2.set_facecolor("#bbbbbb")
    if np.isfinite(lam).sum() > 3 and x.size > 1 and y.size > 1:
        try:
            ax2.contour(x, y, np.ma.masked_invalid(lam), levels=[1.0], colors="w",
                        linewidths=1.0)
        except (ValueError, TypeError):
            pass
    fig.colorbar(m, ax=ax2, label="max |λ| (period-one gait)")
    ax2.set_title("max |λ| (grey: no period-one gait)")
    ymark = float(np.mean(walk_incline_deg)) if walk_incline_deg else float(np.mean(y))
    for axx in axes:
        if walk_incline_deg:
            axx.axhspan(min(walk_incline_deg), max(walk_incline_deg), color="k", alpha=0.08,
                        lw=0)
        axx.axvline(a.design, color="tab:blue", ls="--", lw=1)
        axx.plot([a.design], [ymark], marker="D", color="tab:blue", ms=9, mec="w",
                 label=f"design {a.design:.5g}")
        axx.axvline(a.nominal, color="k", ls=":", lw=1)
        axx.plot([a.nominal], [ymark], marker="*", color="k", ms=12, mec="w",
                 label=f"thesis nominal {a.nominal:.5g}")
        axx.set_xlabel(f"{a.name} [{a.unit}]")
        axx.set_xlim(xe[0], xe[-1])
        axx.set_ylim(min(ye), max(ye))
    axes[0].set_ylabel("incline [deg] (negative = downhill)")
    axes[0].legend(loc="lower right", fontsize=8)
    n_walk = int(walk.sum())
    fig.suptitle(title or f"stability map: {a.name} ({result.options.method.value}; "
                          f"{n_walk}/{walk.size} cells walk)")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


__all__ = ["map_figure_bytes"]
