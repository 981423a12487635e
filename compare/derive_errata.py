"""Exact algebra behind ERRATA.md: the Routh-Hurwitz steps of sections 2.1 and 3.1, the limits in
omega of section 2.4's leading-order displacement, and the first-order finite-radius
coefficient of the Golestanian-Ajdari velocity.

sympy is not a dependency of mjswim; install it into the environment that runs this script
(``.venv/bin/pip install sympy``).  Every identity is asserted, so the script fails if one
does not hold, and the numbers it prints are the ones ERRATA.md quotes.  The tests check the
same statements numerically (tests/test_paper_formulas.py, tests/test_theory.py,
tests/test_errata_more.py).

    python compare/derive_errata.py
"""

import sympy as sp

Js, Jp, K, H, Q, R, P, x = sp.symbols("J_s J_p K H Q R P x", real=True)
Jt = Js + Jp
S = Q**2 - R**2


def show(name, expr):
    print(f"{name}:\n    {expr}")


def check(name, expr):
    """Assert that expr simplifies to zero."""
    assert sp.simplify(sp.expand(expr)) == 0, name
    print(f"[ok] {name}")


def section_2_1():
    print("=== Section 2.1: two identical muscles, lambda1 = 1/2 ===")
    A = sp.Matrix([[0, 0, Q, R], [0, 0, R, Q], [Jp * K, 0, K * Q - Jt, K * R],
                   [0, Jp * K, K * R, K * Q - Jt]])
    _, a3, a2, a1, a0 = sp.Poly((x * sp.eye(4) - A).det(), x).all_coeffs()
    # Symmetric and antisymmetric modes decouple: q = Q + R and Q - R are the eigenvalues of
    # the arm mobility [[Q, R], [R, Q]].
    quad = lambda q: x**2 + (Jt - K * q) * x - Jp * K * q  # noqa: E731
    check("p_A = quad(Q + R) quad(Q - R)", (x * sp.eye(4) - A).det() - quad(Q + R) * quad(Q - R))
    check("a1 = 2 Jp K^2 (Q^2 - R^2) - 2 Jp K Q J~ (erratum 3)", a1 - (2 * Jp * K**2 * S - 2 * Jp * K * Q * Jt))
    a1_printed = Jp * K**2 * S - 2 * Jp * K * Q * Jt

    line2 = a2 + (2 * Jp * K * Q * Jt - Jp * (K * Q) ** 2 + Jp * (K * R) ** 2) / (2 * (Jt - K * Q))
    line3 = a2 + Jp * K * Q / 2 + Jp * K * Q * (Jt - (K * R) ** 2 / (K * Q)) / (2 * (Jt - K * Q))
    check("printed b3, second line = a2 - a1(printed)/a3", line2 - (a2 - a1_printed / a3))
    show("printed b3: third line - second line", sp.factor(sp.simplify(line3 - line2)))
    check("the third line follows from the second with J~ + (KR)^2/(KQ)",
          line2 - (a2 + Jp * K * Q / 2 + Jp * K * Q * (Jt + (K * R) ** 2 / (K * Q)) / (2 * (Jt - K * Q))))
    b3 = a2 - a1 / a3
    check("true b3 = a2 + Jp K Q + Jp K^2 R^2 / (J~ - KQ)",
          b3 - (a2 + Jp * K * Q + Jp * K**2 * R**2 / (Jt - K * Q)))
    check("a2 + Jp K Q = K^2(Q^2-R^2) + J~^2 - 3 Jp K Q - 2 Js K Q (eq. lower_bound_b3, right)",
          a2 + Jp * K * Q - (K**2 * S + Jt**2 - 3 * Jp * K * Q - 2 * Js * K * Q))
    # The step "since |Q| < R": for Q < 0, J~ - (KR)^2/(KQ) <= J~ - KQ  <=>  R^2 <= Q^2.
    check("(J~ - KQ) - (J~ - (KR)^2/(KQ)) = -K (Q^2 - R^2) / Q",
          (Jt - K * Q) - (Jt - (K * R) ** 2 / (K * Q)) + K * S / Q)

    printed = (S * (2 * Jp * K**4 * Q**2 + 2 * Jp * Jt**2 * K**2 - 4 * Jp * Js * K**3 * Q
                    - 6 * Jp**2 * K**3 * Jt * Q)
               - 2 * Jp * Jt * K**3 * Q * S - 2 * Jp * Jt**3 * K * Q + 4 * (Jp * K) ** 2 * Jt * Q**2
               + 4 * Jp * Js * Jt * (K * Q) ** 2 + 2 * (Jt - K * Q) * (Jp * K) ** 2 * R**2)
    bound = sp.expand(a1 * (a2 + Jp * K * Q) - a3 * a0)
    check("true lower bound a1 (a2 + Jp K Q) - a3 a0 = 2 Jp K [K^3 S^2 + Js J~ K S - 3 J~ K^2 Q S"
          " - J~^3 Q + J~ (3 Jp + 2 Js) K Q^2]",
          bound - 2 * Jp * K * (K**3 * S**2 + Js * Jt * K * S - 3 * Jt * K**2 * Q * S - Jt**3 * Q
                                + Jt * (3 * Jp + 2 * Js) * K * Q**2))
    show("printed bound - true bound", sp.factor(sp.expand(printed - bound)))
    show("printed bound - the same bound with the printed a1",
         sp.factor(sp.expand(printed - (a1_printed * (a2 + Jp * K * Q) - a3 * a0))))
    # degree in the rates (Js, Jp, KQ, KR): every term of a1 b3 - a3 b2 has degree 5
    t = sp.Symbol("t", positive=True)
    scaled = printed.subs({Js: t * Js, Jp: t * Jp, K: t * K}, simultaneous=True)
    degrees = sorted({sp.degree(term, t) for term in sp.expand(scaled).as_ordered_terms()})
    show("degrees in the rates of the printed bound's terms (5 expected)", degrees)
    q1, q2 = Q + R, Q - R
    hurwitz3 = sp.expand(a3 * a2 * a1 - a1**2 - a3**2 * a0)
    check("a1 b3 - a3 a0 = (J~ - K(Q+R)) (J~ - K(Q-R)) (a3 a1 + 4 Jp^2 K^2 R^2) / a3",
          a1 * b3 - a3 * a0 - (Jt - K * q1) * (Jt - K * q2) * (a3 * a1 + 4 * Jp**2 * K**2 * R**2) / a3)
    check("Hurwitz determinant Delta_3 = a3 (a1 b3 - a3 a0)", hurwitz3 - a3 * (a1 * b3 - a3 * a0))
    num = {Js: 4, Jp: 3, K: 2, Q: (1 - sp.Rational(10, 3)) / sp.pi, R: (sp.Rational(5, 3) - sp.Rational(3, 4)) / sp.pi}
    print(f"Table 1: a1 b3 - a3 a0 = {float((a1 * b3 - a3 * a0).subs(num)):.2f}, true bound "
          f"{float(bound.subs(num)):.2f}, printed bound {float(printed.subs(num)):.2f}; "
          f"b3 = {float(b3.subs(num)):.3f}, printed lines {float(line2.subs(num)):.3f}, "
          f"{float(line3.subs(num)):.3f}, eq. lower_bound_b3 {float((a2 + Jp * K * Q).subs(num)):.3f}")
    alpha = sp.Symbol("alpha", positive=True)
    Qa, Ra = (1 - 1 / (3 * alpha)) / sp.pi, (1 / (6 * alpha) - sp.Rational(3, 4)) / sp.pi
    for name, e in (("Q", Qa), ("R", Ra), ("Q + R", Qa + Ra), ("Q - R", Qa - Ra)):
        show(f"{name} = 0 at alpha", sp.solve(sp.Eq(e, 0), alpha))


def section_3_1():
    print("=== Section 3.1: muscle and passive spring ===")
    B = sp.Matrix([[P * H, 0, R], [R * H, 0, Q], [K * H * R, Jp * K, K * Q - Jt]])
    _, a2, a1, a0 = sp.Poly((x * sp.eye(3) - B).det(), x).all_coeffs()
    check("a0 = Jp K H (PQ - R^2)", a0 - Jp * K * H * (P * Q - R**2))
    check("a1 a2 - a0 = (Js - QK - PH)(KH(PQ-R^2) - PH J~ - QK Jp) + Jp(-PH J~ - QK Jp) (as printed)",
          a1 * a2 - a0 - ((Js - Q * K - P * H) * (K * H * (P * Q - R**2) - P * H * Jt - Q * K * Jp)
                          + Jp * (-P * H * Jt - Q * K * Jp)))
    # pi^2 (PQ - R^2) with u = 1/(3 alpha), p_i = 1/(2 lambda_i): (3/4) u^2 - (s/2 + 1/4) u + d - (s/2 - 1/4)^2
    u, p1, p2 = sp.symbols("u p1 p2", positive=True)
    det = (p1 - u) * (p2 - u) - (u / 2 - (p1 + p2) / 2 + sp.Rational(1, 4)) ** 2
    show("pi^2 (PQ - R^2) in u = 1/(3 alpha), p_i = 1/(2 lambda_i)", sp.collect(sp.expand(det), u))


def section_2_4():
    print("=== Section 2.4: delta_x at leading order as omega -> infinity and omega -> 0 ===")
    # Identical arms, lambda1 = 1/2: the modes u1 +- u2 decouple (section_2_1).  In mode q
    # (q = Q + R symmetric, Q - R antisymmetric) u' = q tau, tau' = Jp K u + (K q - J~) tau + Js sigma;
    # for sigma = Im(s e^{it}) the periodic response is u = Im(U e^{it}) with U = H(q) s.
    U, T, s, q = sp.symbols("U T s q")
    Hq = -Js * q / (1 + Jp * K * q + sp.I * (K * q - Jt))
    T_of = sp.I * Hq * s / q
    check("U = H(q) s, H(q) = -Js q / (1 + Jp K q + i (K q - J~)), solves the mode's equations",
          sp.I * T_of - (Jp * K * Hq * s + (K * q - Jt) * T_of + Js * s))
    # With s_j = a~_j + i b~_j, u_1,2 = u_+ +- u_-, s_+- = (s_1 +- s_2)/2 and h = conj(H(Q-R)) H(Q+R),
    # eq. deltax_ab gives delta_x / eps^2 = (7 pi alpha / 3) [Re h (b~1 a~2 - b~2 a~1)
    #     + Im h (a~2^2 + b~2^2 - a~1^2 - b~1^2) / 2]                      (tested numerically).
    # Re h multiplies the area of the forcing loop, which vanishes for the paper's in-phase
    # forcing; Im h is one power of omega (or 1/omega) smaller: hence omega^-3 and omega^3 there.
    w = sp.Symbol("w", positive=True)
    js, jp, k = sp.symbols("j_s j_p k", positive=True)

    def h_parts(Js_, Jp_, K_):
        dr = lambda q_: 1 + Jp_ * K_ * q_  # noqa: E731
        di = lambda q_: K_ * q_ - (Js_ + Jp_)  # noqa: E731
        (rp, ip), (rm, im) = (dr(Q + R), di(Q + R)), (dr(Q - R), di(Q - R))
        den = (rp**2 + ip**2) * (rm**2 + im**2)
        return Js_**2 * S * (rm * rp + im * ip) / den, Js_**2 * S * (im * rp - rm * ip) / den

    qs = sp.Symbol("q", real=True)
    Hr = Hq.subs(q, qs)
    re_h, im_h = h_parts(Js, Jp, K)
    h = sp.conjugate(Hr.subs(qs, Q - R)) * Hr.subs(qs, Q + R)
    check("Re h, Im h as used below", sp.simplify(sp.expand_complex(h) - (re_h + sp.I * im_h)))
    # omega -> infinity: Js, Jp, K = js w, jp w, k w with w = 1/omega -> 0 (w = omega -> 0 below)
    limits = {"omega -> infinity (w = 1/omega)": ((js * w, jp * w, k * w),
                                                   (js**2 * S * w**2, -2 * R * js**2 * k * S * w**3)),
              "omega -> 0 (w = omega)": ((js / w, jp / w, k / w),
                                          (js**2 * w**2 / (jp * k) ** 2,
                                           -2 * R * js**2 * (js + jp) * w**3 / (jp**3 * k**3 * S)))}
    for name, (rates, (re_lead, im_lead)) in limits.items():
        re_, im_ = h_parts(*rates)
        check(f"{name}: Re h = {re_lead} + O(w^3)",
              sp.series(re_, w, 0, 3).removeO() - re_lead)
        check(f"{name}: Im h = {im_lead} + O(w^4)",
              sp.series(im_, w, 0, 4).removeO() - im_lead)


def golestanian_ajdari():
    print("=== Golestanian-Ajdari: V/V0 = 1 + c alpha + O(alpha^2), full Oseen mobility ===")
    a, L1, L2 = sp.symbols("a L1 L2", positive=True)
    E = sp.Matrix([[1, 0], [-1, 1], [0, -1]])
    N = sp.Matrix([[0, 1 / L1, 1 / (L1 + L2)], [1 / L1, 0, 1 / L2], [1 / (L1 + L2), 1 / L2, 0]])
    one = sp.Matrix([[1, 1, 1]])
    Pm = (E.T * E).inv()
    beta = sp.Rational(3, 2) * a   # M = (1/(6 pi a)) (I + beta N), mu = 1
    c0 = -(beta / 3) * one * N * E * Pm
    c1 = (beta**2 / 3) * one * N * E * Pm * E.T * N * E * Pm
    curl = lambda c: sp.simplify(sp.diff(c[1], L1) - sp.diff(c[0], L2))  # noqa: E731
    k0, k1 = curl(c0), curl(c1)
    check("curl c0 = (a/3)(1/L1^2 + 1/L2^2 - 1/(L1+L2)^2): the paper's V_0",
          k0 - (a / 3) * (1 / L1**2 + 1 / L2**2 - 1 / (L1 + L2) ** 2))
    show("c0 (the one-form at first order in a)", sp.simplify(c0))
    ratio = sp.factor(sp.simplify(k1 / k0))
    show("curl c1 / curl c0 (general arms)", ratio)
    half = {L1: sp.Rational(1, 2), L2: sp.Rational(1, 2)}
    c = sp.nsimplify(sp.simplify(ratio.subs(half) / a))
    show("equal arms, lengths in body lengths: c", c)
    M = (1 / (6 * sp.pi * a)) * (sp.eye(3) + beta * N)
    G, w = -E.T * M * E, (one * M * E) / 3
    exact = w * G.inv()
    k = sp.simplify(sp.diff(exact[1], L1) - sp.diff(exact[0], L2)).subs(half)
    series = sp.series(sp.simplify(k / k0.subs(half)), a, 0, 3)
    show("exact V/V0 at rest, equal arms", series)
    assert series.removeO().coeff(a, 1) == c


if __name__ == "__main__":
    section_2_1()
    section_3_1()
    section_2_4()
    golestanian_ajdari()
