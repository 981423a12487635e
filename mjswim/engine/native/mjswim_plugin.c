/*
 * The library of mjswim's MuJoCo engine plugins (C99; only the headers and libmujoco of the
 * installed mujoco wheel, plus mjswim_layout.h, which mjswim/engine/layout.py generates from its
 * table and writes beside these sources when it builds them).  Organised as MuJoCo's own plugin/
 * folder: what the plugins share in common.h / common.c, one file per plugin, and here the
 * library's registration of them.
 *
 *   hydro.c    mjswim.hydro   (passive force) the hydrodynamic force on N spheres in 3D;
 *   signal.c   mjswim.signal  (actuator) a Fourier series in time;
 *   hill.c     mjswim.hill    (actuator, one activation) the paper's Hill muscle on a tendon;
 *   bend.c     mjswim.bend    (passive force) bending springs, k_b (1 + cos theta) per triple;
 *   run.c      mjswim_run     a whole run of mj_step with the runner's checks, in one call.
 */
#include "common.h"

mjPLUGIN_LIB_INIT(mjswim) {
  /* an mjpPlugin built for other headers would be read with the wrong layout: register nothing */
  if (abi_mismatch()) {
    mju_warning("mjswim plugins: compiled against MuJoCo headers %d but running with MuJoCo "
                "library %d; not registered (rebuild them for this MuJoCo)",
                mjVERSION_HEADER, mj_version());
    return;
  }
  register_hydro();
  register_signal();
  register_hill();
  register_bend();
}
