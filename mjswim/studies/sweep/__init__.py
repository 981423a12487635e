"""Parameter sweeps: a grid of parameters and forcing coefficients through any route, one CSV
row per grid point.

A sweep is a :class:`Sweep` (what is fixed: route, swimmer, base parameters and forcing, eps,
mobility, route options) and a list of :class:`Axis` (what varies, ``NAME=START:STOP:COUNT``).
Each grid point becomes a :class:`mjswim.cases.Case` and goes through one route
(:func:`evaluate_point`): ``theory`` the leading order, ``ode`` the case's own overdamped orbit
(:meth:`~mjswim.cases.Case.reference_orbit`, the one :class:`~mjswim.models.orbit.Orbit`
record: what ``mjswim ode`` gives), ``mujoco`` :func:`mjswim.simulate.simulate` from that orbit
and its :func:`mjswim.agreement.agreement` with it (what ``mjswim simulate`` gives).

Columns (:mod:`.columns` says each one's meaning; one meaning per name on every route):

    swept inputs..., [motion...], delta_x, delta_x_paper, work, zeta, eta, zeta_paper,
    eta_paper, route extras..., error

* ``delta_x``: the exact mean displacement per period along x of the model's mobility, on
  every route that has it: the theory route's leading order of the exact mean, the orbit's
  ``delta_x``, MuJoCo's centroid (extrapolated to St -> 0); empty for a swimmer off the x axis;
* ``delta_x_paper``: the paper's small-radius formula (eq. ODEsystem3), on the theory and ode
  routes only, empty where it does not apply (the mujoco route; the stokes mobility or a wall;
  a swimmer file that is not three equal spheres on the x axis);
* ``zeta = W / |delta_x|`` and ``eta = 9 alpha delta_x^2 / W`` from ``delta_x`` (from the
  distance off the x axis), ``zeta_paper`` and ``eta_paper`` the same from ``delta_x_paper``;
* a swimmer file's sweep starts with its motion (:data:`~.columns.MOTION`: distance, angle,
  the displacement's and the rotation's components), so the same swimmer named by
  ``--variant two-muscle`` or by ``--swimmer table1`` has the same ``delta_x``, ``zeta``,
  ``eta`` (the reduced model's orbit or the bead model's, 1e-8 apart).

An empty cell: the column does not apply there; ``nan``: the point failed (the reason in
``error``) or the value is undefined.

Swept names (all dimensionless, as in the paper): for the paper's swimmers ``omega`` (Js, Jp,
K, H scale as 1/omega, :meth:`Params.at_frequency`), ``Js``, ``Jp``, ``K`` (both muscle arms),
``H``, ``alpha``, ``lambda1``, ``eps``, the first harmonic's ``a1``, ``b1``, ``a2``, ``b2`` and
``phase`` (arm 2's forcing advanced by ``phase`` radians, sigma~_2(t*) -> sigma~_2(t* +
phase)); for ``variant="passive-arm"`` the fields of
:class:`~mjswim.models.passive_arm.PassiveArmParams`; for a swimmer file (``variant="swimmer"``)
``eps`` and its numeric fields by path (:mod:`.fields`).

The file (:mod:`.csvfile`, :mod:`.store`): ``#`` comment lines with the metadata as JSON (the
meta line says what is swept, ``inputs`` and ``grid``, and what is fixed, ``fixed``: eps is
null there when it is swept), the header, then the rows in the canonical order of the points.
It is rewritten atomically as points finish, under an advisory lock that a second sweep onto
the same file meets and is refused by.  A rerun skips the points already in the file: with
the same settings and another grid it adds the new points (the meta line's ``extended``); any
other difference is refused, named.  A point that fails with one of the package's own errors
(:class:`~mjswim.errors.MjswimError`) gives a row with ``nan`` and the reason in ``error``;
any other exception is a bug and stops the sweep.

Reproducible: a row is a function of its point alone (every orbit from the case's own start,
never from a neighbour's), and rows are written sorted, so the same command gives the same
file to the last bit whatever ran it: one worker, several (:mod:`.executors`), a Dask cluster,
or a sweep interrupted and resumed.

Modules, one job each: :mod:`.grid` (axes, points), :mod:`.fields` (a swimmer file's fields),
:mod:`.spec` (what is fixed, the Case at a point), :mod:`.columns` (the outputs and their
meanings), :mod:`.routes` (one point through a route), :mod:`.csvfile` (the format, reading),
:mod:`.store` (the file during a run: lock, resume, rewrites), :mod:`.executors` (where the
points run), :mod:`.run` (:func:`run_sweep`), :mod:`.select` (what sweep-plot draws).
"""

from .columns import EXTRAS, MEANINGS, MEASURES, MOTION, PAPER_COLUMNS, never_filled, outputs
from .csvfile import FORMAT, FORMAT_VERSION, SweepFile, cell_value, read_sweep
from .errors import FileBusy, SchedulerError, SchedulerLost, SweepError
from .executors import CONNECT_TIMEOUT_S, batch_size, check_address
from .fields import field_path, field_problem, with_field
from .grid import (FORCING_NAMES, PARAM_NAMES, PASSIVE_ARM, PASSIVE_NAMES, SWEEP_VARIANTS,
                   SWEEPABLE, SWIMMER, Axis, grid_points, parse_axis, point_key)
from .routes import evaluate_batch, evaluate_point
from .run import SweepResult, run_sweep, sweep_meta
from .select import Selection, select
from .spec import ROUTE_OPTIONS, Sweep, advance_arm2

__all__ = ["Axis", "Sweep", "SweepError", "FileBusy", "SchedulerError", "SchedulerLost",
           "SweepFile", "SweepResult", "Selection", "parse_axis", "grid_points", "point_key",
           "evaluate_point", "evaluate_batch", "run_sweep", "read_sweep",
           "cell_value", "select", "sweep_meta", "advance_arm2", "field_path", "field_problem",
           "with_field", "check_address", "batch_size", "outputs", "never_filled", "MEASURES",
           "MOTION", "EXTRAS", "MEANINGS", "PAPER_COLUMNS", "PARAM_NAMES", "FORCING_NAMES",
           "SWEEPABLE", "PASSIVE_ARM", "PASSIVE_NAMES", "SWIMMER", "SWEEP_VARIANTS",
           "ROUTE_OPTIONS", "FORMAT", "FORMAT_VERSION", "CONNECT_TIMEOUT_S"]
