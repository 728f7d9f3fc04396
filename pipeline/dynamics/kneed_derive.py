"""Symbolic (sympy) derivation of the planar kneed walker's equations of motion.

Run ``python -m pipeline.dynamics.kneed_derive`` to regenerate
``pipeline/dynamics/_kneed_generated.py`` (committed); ``tests/test_kneed_derive.py`` checks
that re-deriving gives the same file.

Frame and coordinates (see also :mod:`pipeline.dynamics.kneed`)
-------------------------------------------------------------
Slope frame: x along the incline (walking direction), y along the slope normal (up); the
ground is the line y = 0. Gravity is ``g·(−sin α, −cos α)`` in this frame, i.e. the
potential is ``V = Σ m g (y cos α + x sin α)`` (thesis eq. 3-4), so α < 0 is downhill.

q = [xH, yH, θ1U, θ1K, θ2U, θ2K] (thesis order [xH, yH, θU, θK, ψU, ψK]); leg 1 is the
thesis's θ leg, leg 2 its ψ leg (the walker model puts the stance leg in slot 1). Thigh
angle θU is absolute, from the slope normal, positive when the knee is forward (+x) of the
hip; knee angle θK is relative, shank angle φ = θU + θK. Unit vectors of a segment at
angle β: axis a(β) = (sin β, −cos β) (proximal → distal), forward normal
p(β) = (cos β, sin β).

Points (per leg): thigh CoM H + l_U a(θU) + l_UX p(θU); knee K = H + L_U a(θU); shank CoM
K + l_B a(φ) + l_BX p(φ); foot-circle centre C = K + (L_B − R cos ε) a(φ) + R sin ε p(φ)
(the shank end K + L_B a(φ) lies on the circle ε behind its lowest point).

Kinetic energy: hip point mass M; thighs and shanks with inertia about their own CoM.
The hip inertia I_H is not in the model: hip rotation is no coordinate (thesis appendix A
has no I_H term either).

Parameter vector p (27,): [M, g, α, leg1(12), leg2(12)], each leg
[m_U, I_U, L_U, l_U, l_UX, m_B, I_B, L_B, l_B, l_BX, R, eps].
"""

from __future__ import annotations

import sys
from pathlib import Path

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from pipeline.dynamics.kneed_model import LEG_FIELDS

N_P = 3 + 2 * len(LEG_FIELDS)
GENERATED = Path(__file__).with_name("_kneed_generated.py")


def _a(b):
    return sp.Matrix([sp.sin(b), -sp.cos(b)])


def _p(b):
    return sp.Matrix([sp.cos(b), sp.sin(b)])


def symbols():
    """Symbols: q (6), qd (6), parameter vector entries (27) and per-leg dicts."""
    q = sp.Matrix(sp.symbols("q0:6"))
    qd = sp.Matrix(sp.symbols("qd0:6"))
    pv = sp.symbols(f"p0:{N_P}")
    legs = []
    for i in range(2):
        legs.append({name: pv[3 + 12 * i + j] for j, name in enumerate(LEG_FIELDS)})
    return q, qd, pv, legs


def kinematics(q, legs):
    """Per leg: dict of points (2x1 Matrix) and segment angles."""
    H = sp.Matrix([q[0], q[1]])
    out = []
    for i, lp in enumerate(legs):
        tU = q[2 + 2 * i]
        phi = q[2 + 2 * i] + q[3 + 2 * i]
        K = H + lp["L_U"] * _a(tU)
        out.append(dict(
            tU=tU, phi=phi, K=K,
            GU=H + lp["l_U"] * _a(tU) + lp["l_UX"] * _p(tU),
            GB=K + lp["l_B"] * _a(phi) + lp["l_BX"] * _p(phi),
            C=K + (lp["L_B"] - lp["R"] * sp.cos(lp["eps"])) * _a(phi)
            + lp["R"] * sp.sin(lp["eps"]) * _p(phi),
        ))
    return H, out


def derive():
    """All expressions the generated module needs (dict name -> sympy object)."""
    q, qd, pv, legs = symbols()
    M_h, g, alpha = pv[0], pv[1], pv[2]
    H, kin = kinematics(q, legs)

    def vel(r):
        return r.jacobian(q) * qd

    T = sp.Rational(1, 2) * M_h * (vel(H).T * vel(H))[0]
    V = M_h * g * (H[1] * sp.cos(alpha) + H[0] * sp.sin(alpha))
    bodies = []  # (mass, inertia, CoM, angle)
    for lp, k in zip(legs, kin):
        bodies.append((lp["m_U"], lp["I_U"], k["GU"], k["tU"]))
        bodies.append((lp["m_B"], lp["I_B"], k["GB"], k["phi"]))
    for m, I, G, ang in bodies:
        v = vel(G)
        w = (sp.Matrix([ang]).jacobian(q) * qd)[0]
        T += sp.Rational(1, 2) * m * (v.T * v)[0] + sp.Rational(1, 2) * I * w**2
        V += m * g * (G[1] * sp.cos(alpha) + G[0] * sp.sin(alpha))

    Mm = sp.hessian(T, qd)
    Mm = Mm.applyfunc(lambda e: sp.simplify(sp.expand(e)))
    # h = M_dot qd - dT/dq + dV/dq  with  M qdd + h = Q
    Mdot_qd = sp.Matrix([sum(sp.diff((Mm[i, :] * qd)[0], q[j]) * qd[j] for j in range(6))
                         for i in range(6)])
    dT = sp.Matrix([sp.diff(T, q[j]) for j in range(6)])
    dV = sp.Matrix([sp.diff(V, q[j]) for j in range(6)])
    h = Mdot_qd - dT + dV

    out = {"M": Mm, "h": h, "T": T, "V": V}
    # contact: material velocity of the lowest circle point, rows (x tangential, y normal)
    for i, (lp, k) in enumerate(zip(legs, kin)):
        C = k["C"]
        J = sp.Matrix.vstack(C[0:1, :].jacobian(q) + lp["R"] * sp.Matrix([k["phi"]]).jacobian(q),
                             C[1:2, :].jacobian(q))
        Jqd = J * qd
        conv = Jqd.jacobian(q) * qd
        out[f"J{i + 1}"] = J
        out[f"c{i + 1}"] = conv
        out[f"geom{i + 1}"] = sp.Matrix([C[0], C[1], k["phi"], k["K"][0], k["K"][1]])
    # angular momentum about a point (px, py), counter-clockwise positive
    px, py = sp.symbols("px py")
    L = 0
    Hv = vel(H)
    L += M_h * ((H[0] - px) * Hv[1] - (H[1] - py) * Hv[0])
    for m, I, G, ang in bodies:
        v = vel(G)
        w = (sp.Matrix([ang]).jacobian(q) * qd)[0]
        L += m * ((G[0] - px) * v[1] - (G[1] - py) * v[0]) + I * w
    out["L"] = L
    com = sum((m * G for m, _, G, _ in bodies), M_h * H) / (M_h + sum(b[0] for b in bodies))
    out["com"] = com
    return out


# -- code generation -------------------------------------------------------------------

def _printer():
    class P(PythonCodePrinter):
        def _print_Symbol(self, s):
            n = s.name
            if n.startswith("qd"):
                return f"qd[{n[2:]}]"
            if n.startswith("q"):
                return f"q[{n[1:]}]"
            if n.startswith("p") and n[1:].isdigit():
                return f"p[{n[1:]}]"
            return n

    return P({"fully_qualified_modules": False, "standard": "python3"})


def _emit(name, args, assigns, doc):
    """assigns: list of (target string, expr). Uses common subexpressions."""
    pr = _printer()
    exprs = [e for _, e in assigns]
    reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), optimizations="basic")
    lines = [f"def {name}({', '.join(args)}):", f'    """{doc}"""']
    for s, e in reps:
        lines.append(f"    {s} = {pr.doprint(e)}")
    for (tgt, _), e in zip(assigns, reduced):
        lines.append(f"    {tgt} = {pr.doprint(e)}")
    return "\n".join(lines) + "\n"


def generate_source() -> str:
    d = derive()
    parts = [
        '"""GENERATED by pipeline/dynamics/kneed_derive.py -- do not edit.\n\n'
        "Planar kneed walker: q (6,), qd (6,), p (27,) as documented in kneed_derive.\n"
        '"""\n',
        "from math import sin, cos  # noqa: F401\n",
    ]
    M = d["M"]
    parts.append(_emit("mass_matrix", ["q", "p", "out"],
                       [(f"out[{i}, {j}]", M[i, j]) for i in range(6) for j in range(6)],
                       "Mass matrix M(q) (6, 6) into out."))
    parts.append(_emit("bias", ["q", "qd", "p", "out"],
                       [(f"out[{i}]", d["h"][i]) for i in range(6)],
                       "Bias h(q, qd) (6,) with M qdd + h = Q (Coriolis, centrifugal, gravity)."))
    for i in (1, 2):
        J, c, gm = d[f"J{i}"], d[f"c{i}"], d[f"geom{i}"]
        parts.append(_emit(f"contact{i}", ["q", "qd", "p", "J", "c"],
                           [(f"J[{r}, {k}]", J[r, k]) for r in range(2) for k in range(6)]
                           + [(f"c[{r}]", c[r]) for r in range(2)],
                           f"Leg {i} lowest-circle-point velocity Jacobian J (2, 6) rows "
                           "(x, y) and convective term c = Jdot qd (2,)."))
        parts.append(_emit(f"geom{i}", ["q", "p", "out"],
                           [(f"out[{r}]", gm[r]) for r in range(5)],
                           f"Leg {i}: [xC, yC, phi, xK, yK] (foot centre, shank angle, knee)."))
    parts.append(_emit("energy", ["q", "qd", "p", "out"],
                       [("out[0]", d["T"]), ("out[1]", d["V"])],
                       "[kinetic, potential] energy [J]."))
    parts.append(_emit("angular_momentum", ["q", "qd", "p", "px", "py", "out"],
                       [("out[0]", d["L"])],
                       "Angular momentum about (px, py) [kg m^2/s], counter-clockwise."))
    parts.append(_emit("com", ["q", "p", "out"],
                       [("out[0]", d["com"][0]), ("out[1]", d["com"][1])],
                       "Whole-walker centre of mass (x, y) [m]."))
    return "\n\n".join(parts)


def main(argv=None) -> int:
    src = generate_source()
    GENERATED.write_text(src)
    print(f"wrote {GENERATED} ({len(src)} chars)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
