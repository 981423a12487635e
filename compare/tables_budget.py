"""Per swimmer: delta_x, W, zeta, eta from each route and the error budget (which part of the
difference between the leading order and MuJoCo comes from the small-eps expansion, the paper's
small-alpha velocity formula, inertia, time step; the mobility model beside), plus the errata
table.  Writes OUT/tables.md.

    python compare/tables_budget.py [--quick] [--out compare/out]
"""

from _common import setup

from mjswim.studies.crosscheck import errata_checks, routes_and_budget
from mjswim.outputs.report import budget_table, errata_table, routes_table

settings, out, swimmers, progress = setup(__doc__)
lines, comps = [], []
for params, forcing, eps in swimmers:
    comp, _, _ = routes_and_budget(params, forcing, eps, settings, progress)
    comps.append(comp)
    lines += [f"## {params.variant}, eps = {eps:g}", "", *routes_table(comp), "", *budget_table(comp), ""]
lines += ["## Errata", "", *errata_table(errata_checks(comps))]
(out / "tables.md").write_text("\n".join(lines) + "\n")
print("\n".join(lines))
