"""Floquet multipliers of a gait: the eigenvalues of the finite-difference Jacobian ∂P/∂x
of the stride map at its fixed point.

Models whose section state carries a constraint (e.g. the compass gait's θ_ns + θ_s =
−2φ) declare ``n_trivial_multipliers``: that many eigenvalues are identically 0 and are
set aside (the smallest in modulus) before judging stability; they are still reported.
"""

from __future__ import annotations

import numpy as np

from pipeline.dynamics.gait_map import LocalMap, map_jacobian
from pipeline.dynamics.outcomes import StepModel


def floquet(model: StepModel, x: np.ndarray, slope: float, *, n_strides: int = 1,
            rel_step: float | None = None, central: bool = True,
            px: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """(nontrivial, trivial) eigenvalues of ∂Pⁿ/∂x at ``x``; None if the Jacobian fails.

    The ``model.n_trivial_multipliers`` eigenvalues of smallest modulus are the trivial
    ones (section constraints). Nontrivial ones are sorted by decreasing modulus.
    ``central``/``px`` as :func:`map_jacobian` (forward differences: half the map
    evaluations, error O(rel_step) instead of O(rel_step²)).
    """
    r = floquet_jacobian(model, x, slope, n_strides=n_strides, rel_step=rel_step,
                         central=central, px=px)
    return None if r is None else r[:2]


def floquet_jacobian(model: StepModel, x: np.ndarray, slope: float, *, n_strides: int = 1,
                     rel_step: float | None = None, central: bool = True,
                     px: np.ndarray | None = None, local: LocalMap | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """:func:`floquet` and the Jacobian ∂Pⁿ/∂x (n, n) it came from (``local``: see
    :func:`map_jacobian`)."""
    J = map_jacobian(model, x, slope, n_strides=n_strides, rel_step=rel_step, central=central,
                     px=px, local=local)
    if J is None:
        return None
    lam = np.linalg.eigvals(J)
    order = np.argsort(np.abs(lam))
    k = int(getattr(model, "n_trivial_multipliers", 0))
    trivial, rest = lam[order[:k]], lam[order[k:]]
    rest = rest[np.argsort(-np.abs(rest), kind="stable")]
    return rest, trivial, J
