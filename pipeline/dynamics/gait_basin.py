"""A slice of a gait's basin of attraction: a grid over a plane of the Poincaré section.

The plane is spanned by two directions u, v (n,) through the fixed point x*: the grid
point (a, b) starts a walk at x* + a u + b v (the outer leg in stance) and is labelled by
how the walk ends (:func:`pipeline.dynamics.gait_disturb.disturbed_walk` with no
disturbance: ``walks`` when it is back within the return tolerance after the survival
steps, else ``no_return`` or the failure). Directions (:func:`dominant_directions`): the
real and imaginary parts of the stride map's dominant eigenvector for a complex pair,
else its two dominant real eigenvectors, each scaled to unit ∞-norm; or two named state
components (unit vectors). Schwab and Wisse (2001, ASME DETC, "Basin of attraction of the
simplest walking model") found the simplest walker's basin "a small, thin area" of the
(θ, θ̇) plane.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.dynamics.gait_disturb import (RETURN_TOL, SURVIVAL_STEPS, Reference,
                                            disturbed_walk)
from pipeline.dynamics.outcomes import Outcome, StepModel


@dataclass(frozen=True)
class Plane:
    """The slice's plane: unit directions ``u``, ``v`` (n,) and their names, and the
    grid's offsets ``a`` (N,), ``b`` (M,) along them [section-state units]."""

    u: np.ndarray
    v: np.ndarray
    u_name: str
    v_name: str
    a: np.ndarray
    b: np.ndarray


def dominant_directions(jacobian: np.ndarray, state_names, n_trivial: int = 0
                        ) -> tuple[np.ndarray, np.ndarray, str, str]:
    """(u, v, names) of the stride map's dominant modes (module docstring) from its
    Jacobian ∂P/∂x (n, n)."""
    lam, vec = np.linalg.eig(np.asarray(jacobian, dtype=float))
    order = np.argsort(-np.abs(lam), kind="stable")
    lam, vec = lam[order], vec[:, order]

    def unit(w):
        w = np.real_if_close(w)
        w = np.real(w)
        m = float(np.max(np.abs(w)))
        if m == 0.0:
            raise ValueError("a zero eigenvector")
        w = w / m
        k = int(np.argmax(np.abs(w)))
        return w if w[k] > 0 else -w

    if abs(lam[0].imag) > 1e-12:
        return (unit(vec[:, 0].real), unit(vec[:, 0].imag),
                f"Re v1 (|lambda| {abs(lam[0]):.3f})", f"Im v1 (|lambda| {abs(lam[0]):.3f})")
    return (unit(vec[:, 0]), unit(vec[:, 1]),
            f"v1 (lambda {lam[0].real:.3f})", f"v2 (lambda {lam[1].real:.3f})")


def component_directions(state_names, first: str, second: str):
    """Unit vectors of two named state components (u, v, names)."""
    names = list(state_names)
    for nm in (first, second):
        if nm not in names:
            raise ValueError(f"unknown state component {nm!r}; allowed: {', '.join(names)}")
    if first == second:
        raise ValueError(f"the two basin components must differ, got {first!r} twice")
    u, v = np.zeros(len(names)), np.zeros(len(names))
    u[names.index(first)] = 1.0
    v[names.index(second)] = 1.0
    return u, v, first, second


def grid_plane(u, v, u_name, v_name, extent_u: float, extent_v: float, n: int) -> Plane:
    """A plane with ``n`` × ``n`` points over [−extent, extent] along each direction."""
    if not (isinstance(n, (int, np.integer)) and n >= 2):
        raise ValueError(f"basin grid must have at least 2 points a side, got {n!r}")
    for name, e in (("u", extent_u), ("v", extent_v)):
        if not (np.isfinite(e) and e > 0):
            raise ValueError(f"basin extent along {name} must be a finite number > 0, got {e!r}")
    return Plane(np.asarray(u, float), np.asarray(v, float), u_name, v_name,
                 np.linspace(-extent_u, extent_u, n), np.linspace(-extent_v, extent_v, n))


def walk_point(model: StepModel, ref: Reference, x0: np.ndarray, *,
               n_steps: int = SURVIVAL_STEPS, return_tol: float = RETURN_TOL) -> Outcome:
    """How the undisturbed walk from ``x0`` (outer leg in stance) ends."""
    if not np.all(np.isfinite(x0)):
        return Outcome.NONFINITE
    return disturbed_walk(model, ref, [], x0=x0, n_steps=n_steps,
                          return_tol=return_tol).outcome


def walk_row(args) -> list[str]:
    """One grid row (a job for an executor): ``(model, ref, x_starts (m, n), n_steps,
    return_tol)`` → the outcomes' values."""
    model, ref, xs, n_steps, tol = args
    return [walk_point(model, ref, x, n_steps=n_steps, return_tol=tol).value for x in xs]


@dataclass
class BasinSlice:
    """Outcome values (M, N) over the plane (row j: b[j]; column i: a[i])."""

    plane: Plane
    outcomes: list = field(default_factory=list)

    @property
    def returns(self) -> np.ndarray:
        """(M, N) bool: the walk came back to the gait."""
        return np.array([[o == Outcome.WALKS.value for o in row] for row in self.outcomes])

    @property
    def fraction(self) -> float:
        """Fraction of the grid that returns."""
        return float(np.mean(self.returns))

    def counts(self) -> dict:
        out: dict = {}
        for row in self.outcomes:
            for o in row:
                out[o] = out.get(o, 0) + 1
        return dict(sorted(out.items()))

    def shape_of_basin(self) -> dict:
        """Extent of the returning points: along u and v [state units], and the widths
        along the principal axes of their point cloud (std ×√12, a uniform strip's full
        width) with their ratio (thin: ≪ 1)."""
        r = self.returns
        jj, ii = np.nonzero(r)
        if ii.size == 0:
            return {"points": 0}
        a, b = self.plane.a[ii], self.plane.b[jj]
        out = {"points": int(ii.size), "a_range": [float(a.min()), float(a.max())],
               "b_range": [float(b.min()), float(b.max())]}
        if ii.size >= 3:
            cov = np.cov(np.vstack([a, b]))
            w = np.sqrt(np.maximum(np.linalg.eigvalsh(cov), 0.0) * 12.0)
            out["principal_widths"] = [float(w[1]), float(w[0])]
            out["thinness"] = float(w[0] / w[1]) if w[1] > 0 else None
        return out


def start_states(ref: Reference, plane: Plane) -> np.ndarray:
    """Start states (M, N, n) of the grid: x* + a u + b v."""
    x = np.asarray(ref.fixed_points["outer"], dtype=float)
    A, B = np.meshgrid(plane.a, plane.b)
    return x[None, None, :] + A[..., None] * plane.u + B[..., None] * plane.v


__all__ = ["BasinSlice", "Plane", "component_directions", "dominant_directions",
           "grid_plane", "start_states", "walk_point", "walk_row"]
