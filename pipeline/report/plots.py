"""Figures of the design report (matplotlib, Agg), each returned as deterministic PNG bytes.

Colours are fixed per meaning (:data:`COLORS`): outer leg blue, inner leg orange, thesis
nominal black, design blue diamond (as in :mod:`pipeline.stability.plots`), required incline
interval grey. Lengths on drawings are in mm, angles in deg on incline axes, SI elsewhere;
every axis is labelled with its unit. PNG metadata carry no software/version string, so the
same inputs give the same bytes.
"""

from __future__ import annotations

import io
import math
import struct
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

import trimesh  # noqa: E402

from pipeline.dynamics.plots import hip_velocity, leg_series  # noqa: E402
from pipeline.stability.envelope import LegAlignment  # noqa: E402

COLORS = {"outer": "#1f77b4", "inner": "#ff7f0e", "nominal": "#000000", "design": "#1f77b4",
          "required": "#888888", "com": "#d62728", "line": "#2ca02c", "part": "#7f7f7f",
          "measured": "#2ca02c", "catalogue": "#1f77b4", "estimate": "#ff7f0e",
          "modelled": "#9467bd"}
DPI = 90


def png_bytes(fig) -> bytes:
    """PNG of ``fig`` with deterministic metadata; closes the figure."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def _leg_colour(label: str) -> str:
    return COLORS["inner"] if label.startswith("inner") else COLORS["outer"]


# ----------------------------------------------------------------------------- segments
def segment_figure(name: str, length_m: float | None, contributions: Sequence[Mapping],
                   com_m: Sequence[float]) -> bytes:
    """Side view (segment x forward to the right, segment y distal downwards) of one
    segment: its axis from the proximal joint (0, 0) to the distal joint at ``length_m``,
    each placement line's CoM (marker area ∝ mass) and the segment CoM (red cross).
    ``contributions``: massprops.json segment contributions (``com_m`` segment frame [m],
    ``mass_kg``); ``com_m`` (3,) the segment CoM [m]."""
    fig, ax = plt.subplots(figsize=(3.6, 4.2))
    if length_m:
        ax.plot([0, 0], [0, -1e3 * length_m], color=COLORS["part"], lw=3, alpha=0.5,
                label="segment axis")
        ax.plot([0], [-1e3 * length_m], "o", mfc="w", mec="k", ms=8, label="distal joint")
    ax.plot([0], [0], "o", mfc="k", mec="k", ms=8, label="proximal joint")
    masses = np.array([float(c["mass_kg"]) for c in contributions]) if contributions else np.zeros(0)
    if masses.size:
        xs = np.array([1e3 * c["com_m"][0] for c in contributions])
        ys = np.array([-1e3 * c["com_m"][1] for c in contributions])
        size = 400 * masses / max(masses.max(), 1e-12) + 4
        ax.scatter(xs, ys, s=size, color=COLORS["part"], alpha=0.45, lw=0,
                   label="parts (area ∝ mass)")
    ax.plot([1e3 * com_m[0]], [-1e3 * com_m[1]], "X", color=COLORS["com"], ms=11,
            mec="w", label="segment CoM")
    ax.set_xlabel("x forward [mm]")
    ax.set_ylabel("−y (distal down) [mm]")
    ax.set_title(name.replace("_", " "))
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return png_bytes(fig)


def leg_alignment_figure(legs: Mapping[str, object],
                         alignments: Mapping[str, LegAlignment]) -> bytes:
    """Each locked planar leg (``{leg name: PlanarLeg}``) in its leg frame, knee at its
    stop: thigh and shank axes, the foot arc, the foot-circle centre, the hip–foot-centre
    line (the thesis's efficiency criterion: the leg CoM should lie on it) and the CoM
    (``alignments``: the gate's :func:`pipeline.stability.envelope.locked_leg_alignment`
    of each leg)."""
    fig, axes = plt.subplots(1, len(legs), figsize=(3.4 * len(legs), 5.2), squeeze=False)
    for ax, (name, leg) in zip(axes[0], legs.items()):
        al = alignments[name]
        t = leg.knee_stop
        ex = np.array([math.cos(t), -math.sin(t)])
        ey = np.array([math.sin(t), math.cos(t)])
        knee = np.array([0.0, leg.L_U])
        ankle = knee + leg.L_B * ey
        foot = np.array(al.foot_centre_m)
        c = COLORS[name] if name in COLORS else COLORS["outer"]
        f = lambda p: (1e3 * p[0], -1e3 * p[1])  # noqa: E731  leg frame → drawing (mm, y up)
        ax.plot(*zip(f((0, 0)), f(knee)), color=c, lw=3, label="thigh axis")
        ax.plot(*zip(f(knee), f(ankle)), color=c, lw=3, alpha=0.6, label="shank axis")
        # foot arc: the shank end is on the circle, ε behind its lowest point
        down = ey  # lowest point direction from the centre ≈ along the shank
        ang0 = math.atan2(-down[1], down[0])
        arc = np.linspace(ang0 - 0.6, ang0 + 0.6, 60)
        pts = foot[None, :] + leg.R * np.stack([np.cos(arc), -np.sin(arc)], axis=1)
        ax.plot(1e3 * pts[:, 0], -1e3 * pts[:, 1], color="k", lw=1.5, label="foot arc")
        ax.plot(*zip(f((0, 0)), f(foot)), color=COLORS["line"], ls="--", lw=1.2,
                label="hip–foot-centre line")
        ax.plot(*f(foot), "+", color=COLORS["line"], ms=10, label="foot-circle centre")
        cu = np.array([leg.l_UX, leg.l_U])
        cb = knee + leg.l_BX * ex + leg.l_B * ey
        ax.plot(*f(cu), "o", color=c, ms=6, mec="w", label="thigh CoM")
        ax.plot(*f(cb), "s", color=c, ms=6, mec="w", label="shank CoM")
        ax.plot(*f(al.com_m), "X", color=COLORS["com"], ms=11, mec="w",
                label=f"leg CoM ({1e3 * al.offset_m:+.2f} mm off the line)")
        ax.plot(0, 0, "o", color="k", ms=7)
        ax.set_xlabel("x forward [mm]")
        ax.set_ylabel("height from the hip [mm]")
        ax.set_title(f"{name} leg, knee locked")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6.5, loc="upper right")
    fig.tight_layout()
    return png_bytes(fig)


def mass_share_figure(segments: Mapping[str, Mapping[str, float]]) -> bytes:
    """Stacked horizontal bars: each segment's mass [kg] by mass source
    (``{segment: {source: kg}}``)."""
    fig, ax = plt.subplots(figsize=(7, 2.8))
    names = list(segments)
    left = np.zeros(len(names))
    sources = sorted({s for d in segments.values() for s in d})
    for src in sources:
        v = np.array([segments[n].get(src, 0.0) for n in names])
        ax.barh(names, v, left=left, color=COLORS.get(src, COLORS["part"]), label=src)
        left += v
    ax.set_xlabel("mass [kg]")
    ax.set_title("segment mass by source")
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return png_bytes(fig)


# ----------------------------------------------------------------------------- stability
def _shade(ax, required_deg):
    if required_deg:
        ax.axvspan(min(required_deg), max(required_deg), color=COLORS["required"], alpha=0.15,
                   lw=0, label="required inclines")


def gait_vs_incline_figure(rows: Sequence[Mapping], required_deg: Sequence[float]) -> bytes:
    """Step length [m], speed [m/s], step period [s] and max |λ| [-] of the design's
    period-one gait against incline [deg]. ``rows``: dicts with ``incline_deg``,
    ``step_length_m``, ``speed_m_s``, ``step_period_s``, ``max_abs_eigenvalue``, ``walks``."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.2), sharex=True)
    spec = (("step_length_m", "step length [m]"), ("speed_m_s", "speed along the slope [m/s]"),
            ("step_period_s", "step period [s]"), ("max_abs_eigenvalue", "max |λ| [-]"))
    x = np.array([r["incline_deg"] for r in rows], dtype=float)
    ok = np.array([bool(r.get("walks")) for r in rows])
    for ax, (key, label) in zip(axes.ravel(), spec):
        y = np.array([np.nan if r.get(key) is None else r[key] for r in rows], dtype=float)
        _shade(ax, required_deg)
        ax.plot(x, y, "-", color=COLORS["outer"], lw=1)
        ax.plot(x[ok], y[ok], "o", color=COLORS["measured"], ms=5, label="walks (stable, confirmed)")
        ax.plot(x[~ok], y[~ok], "o", color=COLORS["com"], ms=5, label="does not walk")
        if key == "max_abs_eigenvalue":
            ax.axhline(1.0, color="k", ls=":", lw=1, label="|λ| = 1")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("incline [deg] (negative = downhill)")
    axes[0, 0].legend(fontsize=7, loc="best")
    fig.suptitle("design gait against incline")
    fig.tight_layout()
    return png_bytes(fig)


def margins_figure(margins: Sequence[Mapping]) -> bytes:
    """Each parameter's margin and the required margin as shares of its Table 3-2 range
    width [%]. ``margins``: :meth:`pipeline.stability.envelope.Margin.to_dict` dicts."""
    fig, ax = plt.subplots(figsize=(7, 3.2))
    names = [m["parameter"] for m in margins]
    share = [100 * (m["share_of_range"] or 0.0) for m in margins]
    lim = [100 * (m["limit_share"] or 0.0) for m in margins]
    col = [COLORS["measured"] if m["passed"] else COLORS["com"] for m in margins]
    ax.bar(names, share, color=col, label="margin (green pass / red fail)")
    ax.plot(names, lim, "_", color="k", ms=22, mew=2, label="required")
    ax.set_ylabel("margin [% of range width]")
    ax.set_xlabel("parameter")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return png_bytes(fig)


def walk_figure(model, walk, title: str) -> bytes:
    """Angles, rates, limit cycles (angle vs rate) and hip velocity of a recorded walk
    (:class:`pipeline.dynamics.gait.Walk`); outer leg blue, inner orange, shank dashed."""
    series = leg_series(model, walk)
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.6))
    ax_a, ax_r, ax_c, ax_v = axes.ravel()
    for label, (t, a, r) in sorted(series.items()):
        kw = dict(color=_leg_colour(label), ls="--" if "shank" in label else "-", lw=1.1,
                  label=label)
        ax_a.plot(t, a, **kw)
        ax_r.plot(t, r, **kw)
        ax_c.plot(a, r, **kw)
    ax_a.set(xlabel="time [s]", ylabel="angle [rad]", title="angles")
    ax_r.set(xlabel="time [s]", ylabel="angular rate [rad/s]", title="angular rates")
    ax_c.set(xlabel="angle [rad]", ylabel="angular rate [rad/s]", title="limit cycles")
    hv = hip_velocity(model, walk)
    if hv is not None:
        t, v = hv
        ax_v.plot(t, v[:, 0], color="k", lw=1.1, label="along slope")
        ax_v.plot(t, v[:, 1], color=COLORS["com"], lw=1.1, label="normal to slope")
        ax_v.set(xlabel="time [s]", ylabel="hip velocity [m/s]", title="hip velocity")
        ax_v.legend(fontsize=7)
    else:
        ax_v.set_axis_off()
    for ax in (ax_a, ax_r, ax_c, ax_v):
        ax.grid(True, alpha=0.3)
    ax_a.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return png_bytes(fig)


# ----------------------------------------------------------------------------- parts
def read_stl(data: bytes) -> np.ndarray:
    """Triangles (n, 3, 3) [mm] of a binary STL (ASCII accepted too)."""
    if len(data) >= 84:
        n = struct.unpack_from("<I", data, 80)[0]
        if 84 + 50 * n == len(data):
            rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                                      ("a", "<u2")]), count=n, offset=84)
            return rec["v"].astype(float)
    text = data.decode("ascii", errors="replace").split()
    coords = []
    for i, w in enumerate(text):
        if w == "vertex":
            coords.append([float(text[i + 1]), float(text[i + 2]), float(text[i + 3])])
    if not coords or len(coords) % 3:
        raise ValueError("not an STL file")
    return np.asarray(coords, dtype=float).reshape(-1, 3, 3)


LIGHT = np.array([-0.4, -0.5, 0.77])  # fixed light direction (part frame, normalised below)
VIEW = (28.0, -58.0)                  # elevation, azimuth [deg]


def part_thumbnail(stl: bytes, title: str = "") -> bytes:
    """A shaded thumbnail of an STL part (fixed view :data:`VIEW` and light :data:`LIGHT`,
    Lambert shading), axes hidden; the bounding box size in mm in the caption."""
    tri = read_stl(stl)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
    light = LIGHT / np.linalg.norm(LIGHT)
    shade = 0.35 + 0.65 * np.clip(n @ light, 0.0, 1.0)
    base = np.array([0.55, 0.70, 0.85])
    fc = np.clip(shade[:, None] * base[None, :], 0, 1)
    fig = plt.figure(figsize=(2.4, 2.4))
    ax = fig.add_subplot(projection="3d")
    ax.add_collection3d(Poly3DCollection(tri, facecolors=fc, edgecolors="none", linewidths=0))
    lo, hi = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
    c, r = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) or 1.0
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(*VIEW)
    ax.set_axis_off()
    size = hi - lo
    ax.set_title(f"{title}\n{size[0]:.0f} × {size[1]:.0f} × {size[2]:.0f} mm", fontsize=7)
    fig.subplots_adjust(0, 0, 1, 0.86)
    return png_bytes(fig)


# ----------------------------------------------------------------------------- assembly
# the two views of the assembled robot (elevation, azimuth in deg, matplotlib axes: x
# forward, y the robot's left, z up): from its left side, and a 3/4 view from front left
ASSEMBLY_VIEWS = (("side view (from the left)", 0.0, -90.0), ("3/4 view", 22.0, -50.0))
# vertex clustering cell of the drawing's decimation, as a fraction of the bounding diagonal
ASSEMBLY_CELL = 1.0 / 300.0
GLTF_TO_MPL = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # rotation


def _segment_colour(segment: str) -> np.ndarray:
    key = "outer" if segment.startswith("outer") else "inner" if segment.startswith("inner") \
        else "part"
    return np.array(matplotlib.colors.to_rgb(COLORS[key]))


def glb_triangles(glb: bytes) -> list[tuple[str, str, np.ndarray]]:
    """Every mesh node of a binary glTF (metres, +Y up) as (node name, segment,
    triangles (n, 3, 3) in the GLB's world frame [m]), in node-name order. The segment is
    the node's ``segment`` extra, else the name up to its first ``/``."""
    scene = trimesh.load(trimesh.util.wrap_as_stream(glb), file_type="glb", force="scene",
                         process=False)
    edges = scene.graph.transforms.edge_data
    parents = scene.graph.transforms.parents
    out = []
    for node in sorted(scene.graph.nodes_geometry):
        T, geom = scene.graph[node]
        mesh = scene.geometry[geom]
        meta = edges.get((parents.get(node), node), {}).get("metadata") or {}
        segment = str(meta.get("segment") or node.partition("/")[0])
        v = trimesh.transform_points(np.asarray(mesh.vertices, dtype=float), T)
        out.append((node, segment, v[np.asarray(mesh.faces)]))
    return out


def decimate(tri: np.ndarray, cell: float) -> np.ndarray:
    """Vertex-clustering decimation of triangles (n, 3, 3): vertices snapped to the centre
    of their cubic cell of edge ``cell`` (same unit), degenerate triangles dropped (a
    drawing's simplification, not a mesh repair: shapes finer than a cell disappear)."""
    if cell <= 0 or tri.size == 0:
        return tri
    snapped = (np.floor(tri / cell) + 0.5) * cell
    keys = np.floor(tri / cell).astype(np.int64)
    a, b, c = keys[:, 0], keys[:, 1], keys[:, 2]
    keep = ~(np.all(a == b, axis=1) | np.all(b == c, axis=1) | np.all(a == c, axis=1))
    kept = snapped[keep]
    # one copy of triangles that collapsed onto the same cells (order kept: deterministic)
    _, vid = np.unique(keys[keep].reshape(-1, 3), axis=0, return_inverse=True)
    _, first = np.unique(np.sort(vid.reshape(-1, 3), axis=1), axis=0, return_index=True)
    return kept[np.sort(first)]


def assembly_figure(glb: bytes, title: str = "") -> bytes:
    """The assembled robot of a binary glTF (metres, +Y up, x forward: the GLB of the
    report's assembly section), side view and 3/4 view, orthographic, Lambert shading,
    coloured by segment (outer leg blue, inner leg orange, hip grey); lengths in mm.
    Meshes are decimated by vertex clustering (:data:`ASSEMBLY_CELL`) for drawing."""
    parts = glb_triangles(glb)
    if not parts:
        raise ValueError("the assembly GLB holds no mesh")
    allv = np.concatenate([t.reshape(-1, 3) for _, _, t in parts]) @ GLTF_TO_MPL.T * 1e3
    lo, hi = allv.min(axis=0), allv.max(axis=0)
    cell = float(np.linalg.norm(hi - lo)) * ASSEMBLY_CELL
    tris, colours = [], []
    light = np.array([0.45, -0.6, 0.65])
    light /= np.linalg.norm(light)
    for _, segment, t in parts:
        t = decimate(t @ GLTF_TO_MPL.T * 1e3, cell)
        n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        norm = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
        shade = 0.4 + 0.6 * np.abs(n @ light)
        tris.append(t)
        colours.append(np.clip(shade[:, None] * _segment_colour(segment)[None, :], 0, 1))
    tri, fc = np.concatenate(tris), np.concatenate(colours)
    fig = plt.figure(figsize=(8.0, 6.4))
    c, r = 0.5 * (lo + hi), 0.5 * (hi - lo)
    for k, (label, elev, azim) in enumerate(ASSEMBLY_VIEWS):
        ax = fig.add_subplot(1, len(ASSEMBLY_VIEWS), k + 1, projection="3d")
        ax.add_collection3d(Poly3DCollection(tri, facecolors=fc, edgecolors="none",
                                             linewidths=0))
        for i, setter in enumerate((ax.set_xlim, ax.set_ylim, ax.set_zlim)):
            setter(c[i] - r[i], c[i] + r[i])
        ax.set_box_aspect(tuple(np.maximum(hi - lo, 1e-6)))
        ax.set_proj_type("ortho")
        ax.view_init(elev, azim)
        ax.set_xlabel("x forward [mm]", fontsize=7)
        ax.set_ylabel("left [mm]", fontsize=7)
        ax.set_zlabel("up [mm]", fontsize=7)
        ax.tick_params(labelsize=6)
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(matplotlib.ticker.MaxNLocator(4))
        if elev == 0.0:
            ax.set_yticks([])
            ax.set_ylabel("")
        ax.set_title(label, fontsize=9)
    fig.suptitle(title or f"assembled robot: {len(parts)} placed parts "
                 f"({len(tri)} triangles drawn)", fontsize=9)
    fig.subplots_adjust(0.0, 0.02, 1.0, 0.92, wspace=0.05)
    return png_bytes(fig)


__all__ = ["ASSEMBLY_VIEWS", "COLORS", "assembly_figure", "decimate", "gait_vs_incline_figure",
           "glb_triangles", "leg_alignment_figure", "margins_figure",
           "mass_share_figure", "part_thumbnail", "png_bytes", "read_stl", "segment_figure",
           "walk_figure"]
