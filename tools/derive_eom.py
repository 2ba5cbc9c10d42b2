"""Independent symbolic derivation of the machine's equations of motion (Lagrange, 2nd kind).

Builds the positions of every mass point from the generalised coordinates q = [x, y, alpha,
phi1, phi2, tau], the kinetic energy T, the potential V and the Rayleigh dissipation D, and
derives

    M(q) = d^2 T / dq_dot^2,
    rhs(q, q_dot) = Q_nc - sum_j d^2 L/(dq_dot_i dq_j) q_dot_j + dL/dq_i,
    Q_nc = -dD/dq_dot + motors,

so that M q_ddot = rhs. Nothing here is shared with the numba kernels in
conveyor_twin/physics/machine.py (as a matrix: machine_solve.py): the tests evaluate both at random
states and compare.

Run ``python tools/derive_eom.py`` to print M and rhs.
"""

from __future__ import annotations

import argparse

import sympy as sp

Q_NAMES = ("x", "y", "alpha", "phi1", "phi2", "tau")
PARAM_NAMES = (
    "m_r",
    "m_e",
    "m_1",
    "m_2",
    "J_r",
    "J_e",
    "J_1",
    "J_2",
    "e_1",
    "e_2",
    "a_1",
    "h_1",
    "a_2",
    "h_2",
    "l_1",
    "l_2",
    "h",
    "beta",
    "k_x",
    "k_y",
    "k_tau",
    "b_x",
    "b_y",
    "b_tau",
    "b_s1",
    "b_s2",
    "g",
    "M_1",
    "M_2",
)  # M_1, M_2: the motor torques at the current speeds (eq. 11 evaluated outside)


def derive():
    """Return (q, qd, params, M, rhs) as sympy objects."""
    q = sp.symbols(Q_NAMES)
    qd = sp.symbols(tuple(n + "_d" for n in Q_NAMES))
    P = dict(zip(PARAM_NAMES, sp.symbols(PARAM_NAMES)))
    x, y, alpha, phi1, phi2, tau = q
    t = sp.Symbol("t")
    # time-dependent versions for the velocities of points
    qt = [sp.Function(n)(t) for n in Q_NAMES]
    to_t = dict(zip(q, qt))
    from_t = {**{sp.Derivative(f, t): v for f, v in zip(qt, qd)}, **{f: s for f, s in zip(qt, q)}}

    def rot(a, v):
        return sp.Matrix(
            [sp.cos(a) * v[0] - sp.sin(a) * v[1], sp.sin(a) * v[0] + sp.cos(a) * v[1]]
        )

    def velocity(r):
        return r.subs(to_t).diff(t).subs(from_t)

    centre = sp.Matrix([x, y])
    u1 = sp.Matrix([sp.cos(phi1), sp.sin(phi1)])
    u2 = sp.Matrix([sp.cos(phi2), -sp.sin(phi2)])  # counter-rotating
    r_u1 = centre + rot(alpha, sp.Matrix([P["a_1"], P["h_1"]]) + P["e_1"] * u1)
    r_u2 = centre + rot(alpha, sp.Matrix([P["a_2"], P["h_2"]]) + P["e_2"] * u2)
    n = sp.Matrix([sp.cos(P["beta"]), sp.sin(P["beta"])])
    r_e = centre + rot(alpha, tau * n)

    def ke(m, r):
        v = velocity(r)
        return sp.Rational(1, 2) * m * (v.T * v)[0]

    alpha_d, phi1_d, phi2_d = qd[2], qd[3], qd[4]
    T = (
        ke(P["m_r"], centre)
        + ke(P["m_1"], r_u1)
        + ke(P["m_2"], r_u2)
        + ke(P["m_e"], r_e)
        + sp.Rational(1, 2) * (P["J_r"] + P["J_e"]) * alpha_d**2
        + sp.Rational(1, 2) * P["J_1"] * (alpha_d + phi1_d) ** 2
        + sp.Rational(1, 2) * P["J_2"] * (alpha_d - phi2_d) ** 2
    )

    # suspension: two springs (each k_x, k_y) at (l_1, -h), (-l_2, -h); preloaded, so only the
    # displacement from the static position counts; the eccentric weight m_i g of the unbalances
    V = sp.Rational(1, 2) * P["k_tau"] * tau**2
    D = sp.Rational(1, 2) * P["b_tau"] * qd[5] ** 2
    for Px in (P["l_1"], -P["l_2"]):
        attach = sp.Matrix([Px, -P["h"]])
        d = centre + rot(alpha, attach) - attach
        dd = velocity(d)
        V += sp.Rational(1, 2) * (P["k_x"] * d[0] ** 2 + P["k_y"] * d[1] ** 2)
        D += sp.Rational(1, 2) * (P["b_x"] * dd[0] ** 2 + P["b_y"] * dd[1] ** 2)
    V += P["g"] * (
        P["m_1"] * rot(alpha, P["e_1"] * u1)[1] + P["m_2"] * rot(alpha, P["e_2"] * u2)[1]
    )

    L = T - V
    Q_nc = [-sp.diff(D, v) for v in qd]
    Q_nc[3] += P["M_1"] - P["b_s1"] * phi1_d
    Q_nc[4] += P["M_2"] - P["b_s2"] * phi2_d

    M = sp.Matrix(6, 6, lambda i, j: sp.diff(T, qd[i], qd[j]))
    rhs = sp.Matrix(
        [
            Q_nc[i] - sum(sp.diff(L, qd[i], q[j]) * qd[j] for j in range(6)) + sp.diff(L, q[i])
            for i in range(6)
        ]
    )
    return q, qd, P, M, rhs


def lambdified():
    """Numerical functions M(q, params) and rhs(q, qd, params) (numpy), params in PARAM_NAMES
    order."""
    q, qd, P, M, rhs = derive()
    params = [P[n] for n in PARAM_NAMES]
    return (sp.lambdify([q, params], M, "numpy"), sp.lambdify([q, qd, params], rhs, "numpy"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description="Print the machine's M(q) and rhs, derived symbolically."
    )
    ap.parse_args(argv)  # no options: anything given is refused, in one line, exit status 2
    q, qd, P, M, rhs = derive()
    sp.pprint(sp.simplify(M))
    for i, r in enumerate(rhs):
        print(f"rhs[{Q_NAMES[i]}] =", sp.simplify(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
