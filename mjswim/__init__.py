"""mjswim: the three-sphere swimmer with Hill-type muscle arms, checked three ways.

The package, in the order data flows (imports point one way, down this list):

* shared: ``errors`` (the package's error types), ``settings`` (each stage's settings and their
  defaults), ``files`` (checked, atomic output), ``progress``;
* inputs: ``params`` (the paper's dimensionless numbers and tables), ``forcing`` (the active
  tension's Fourier series), ``swimmers`` (bead swimmers read from swimmer files: every swimmer
  of the package is one), ``cases`` (what a command names, as one swimmer and its reference
  orbit);
* the force law and the measures: ``hydro`` (the one mobility of N spheres in 3D, used by every
  route), ``metrics``;
* ``models``: the paper's reduced ODE model (``reduced``), its leading order (``theory``), the
  paper's printed formulas (``paper_formulas``), the general overdamped bead model (``beads``),
  the 2015 passive-arm swimmer (``passive_arm``), the prescribed stroke (``stroke``), and the
  one periodic-orbit entry point and record (``orbit``, over ``collocation`` and shooting);
* ``engine``: the MuJoCo route's machinery: the engine plugins (``plugin``, C in ``native/``), the
  one builder of every swimmer's model (``builder``, from the frame in ``mjcf/``), the compiled
  swimmer (``swimmer``) and the one stepping loop (``runner``); ``simulate`` runs them and
  extrapolates to the overdamped limit, ``agreement`` compares the result with an orbit,
  ``presets`` writes the shipped MJCF files;
* ``studies``: optimal frequencies and forcings, stability, sweeps, and the cross-check;
* ``outputs``: the report, its figures, the videos (the only modules that import matplotlib or a
  renderer);
* ``cli``: the ``mjswim`` command.
"""

__version__ = "0.1.0"
