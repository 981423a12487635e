"""``mjswim theory``: the leading order in eps (the paper's swimmers) or in d2 (the passive arm).

Thin: parse, call :func:`mjswim.models.theory.leading_order` or
:func:`mjswim.models.passive_arm.leading_order`, print a table or ``--json``.
"""

from __future__ import annotations

from .common import echo, emit, forcing_from_args, kind_of, params_from_args

#: The command defined here, with the one-line help ``mjswim --help`` lists.
COMMANDS = {"theory": "leading-order theory: delta_x, W, zeta, eta per eps^2 (passive arm: "
                      "per d2^2, optimal H); stability"}


def add_parser(sub, parents):
    P = parents
    swimmers = [P.variant, P.params, P.forcing, P.passive]
    p = sub.add_parser("theory", parents=swimmers + [P.mobility, P.json],
                       help=COMMANDS["theory"],
                       description="Leading-order (small eps) theory: the linearised system solved "
                                   "harmonic by harmonic, delta_x and W at order eps^2, eigenvalues "
                                   "and the Routh-Hurwitz test. --variant passive-arm: leading "
                                   "order in the stroke amplitude d2 (delta_x, W per d2^2), the "
                                   "passive arm's relaxation rate kappa and the stiffness H_opt "
                                   "(kappa = 1) that maximises |delta_x|.")
    p.set_defaults(func=run)
    return p



def theory_passive_arm(args) -> int:
    """``theory --variant passive-arm``: leading order in d2 (:func:`mjswim.models.passive_arm.leading_order`)."""
    from .common import passive_from_args

    p = passive_from_args(args)
    from ..models.passive_arm import leading_order  # after the input is checked

    th = leading_order(p, args.mobility)
    out = {"variant": "passive-arm", **th.as_dict()}
    paper = th.delta_x_paper_per_d2sq is not None
    lines = [f"leading order in d2 (passive-arm: H={p.H:g}, damping={p.damping:g}, alpha={p.alpha:g}, "
             f"lambda1={p.lambda1:g}, d2={p.d2:g}, phi2={p.phi2:g}, mobility={args.mobility})",
             f"  delta_x / d2^2        {th.delta_x_per_d2sq: .6e}   (exact mean velocity)",
             (f"  delta_x_paper / d2^2  {th.delta_x_paper_per_d2sq: .6e}   (the paper's velocity formula V_0)"
              if paper else "  delta_x_paper          n/a (the paper's formula needs interacting spheres)"),
             f"  W / d2^2              {th.work_per_d2sq: .6e}",
             f"  zeta = W/|delta_x|    {th.zeta: .6e}",
             f"  eta / d2^2            {th.eta_per_d2sq: .6e}",
             f"  at d2 = {p.d2:g}: delta_x {out['delta_x']: .6e}, W {out['work']: .6e}",
             f"  kappa                 {th.kappa:.6g}   (relaxation rate of the passive arm; "
             f"lag {th.lag:.4g} rad)",
             f"  H_opt                 {th.H_opt:.6g}   (kappa = 1: delta_x / d2^2 there "
             f"{th.delta_x_opt_per_d2sq: .6e})",
             f"  leading arm           {out['leading_arm']}"]
    emit(out, args.json, lines)
    return 0


def run(args) -> int:
    if kind_of(args) == "passive-arm":
        return theory_passive_arm(args)
    params, forcing = params_from_args(args), forcing_from_args(args)
    from ..models.theory import leading_order  # scipy: after the input is checked

    th = leading_order(params, forcing, args.mobility)
    # delta_x is the exact mean velocity's under the mobility; the paper's small-radius formula
    # (eq. ODEsystem3, a leading order of the Oseen interaction) under its own name, and not
    # under the stokes mobility, where the spheres do not interact and nothing moves.
    paper = th.delta_x_paper_per_eps2 is not None
    out = echo(args, params, forcing, mobility=args.mobility,
               delta_x_per_eps2=th.delta_x_per_eps2, delta_x_paper_per_eps2=th.delta_x_paper_per_eps2,
               work_per_eps2=th.work_per_eps2, zeta=th.zeta, eta_per_eps2=th.eta_per_eps2,
               zeta_paper=th.zeta_paper, eta_paper_per_eps2=th.eta_paper_per_eps2,
               eigenvalues=[[float(e.real), float(e.imag)] for e in th.eigenvalues],
               characteristic_polynomial=[float(c) for c in th.characteristic_polynomial],
               routh_first_column=[float(c) for c in th.routh_first_column], stable=th.stable)
    lines = [f"leading order in eps ({params.variant}, omega={args.omega}, mobility={args.mobility})",
             f"  delta_x / eps^2        {th.delta_x_per_eps2: .6e}   (exact mean velocity of the "
             f"{args.mobility} mobility)",
             (f"  delta_x_paper / eps^2  {th.delta_x_paper_per_eps2: .6e}   (the paper's small-radius "
              "formula, eq. ODEsystem3)"
              if paper else "  delta_x_paper          n/a (the paper's formula needs interacting spheres)"),
             f"  W / eps^2              {th.work_per_eps2: .6e}",
             f"  zeta = W/|delta_x|     {th.zeta: .6e}",
             f"  eta / eps^2            {th.eta_per_eps2: .6e}",
             "  eigenvalues of A       " + ", ".join(f"{e.real:.4g}{e.imag:+.4g}j" for e in th.eigenvalues),
             f"  stable (Routh-Hurwitz) {th.stable}"]
    emit(out, args.json, lines)
    return 0
