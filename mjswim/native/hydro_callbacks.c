/*
 * Native MuJoCo callbacks of the mjswim multibody swimmer.
 *
 *   mjswim_passive  (mjcb_passive): adds the hydrodynamic interaction between the three
 *                   spheres, f = -(R(q) - b0 I) v, to qfrc_passive, where R = M^-1 is the
 *                   resistance matrix of the mobility relations (paper, eqs. oseen1-oseen3)
 *                   and b0 = 6 pi mu a is the isolated-sphere drag that the model already
 *                   carries as joint damping (integrated implicitly by MuJoCo).  It is the
 *                   same force law as mjswim/hydro.py; tests compare the two to 1e-12.
 *                   It also checks the geometry every step and records the first violation.
 *   mjswim_control  (mjcb_control): ctrl_k(t) = c0_k + sum_j a_kj sin(j w t) + b_kj cos(j w t).
 *
 * Both do nothing for a model without the numeric fields below, so installing them cannot
 * disturb other MuJoCo models in the same process.
 *
 * numeric "mjswim_hydro" (layout version 1):
 *   [0] 1 (layout version)   [1] a   [2] mu   [3] mobility: 0 stokes, 1 oseen, 2 rpy
 *   [4] b0 (drag already applied as joint damping)
 *   [5..7] qpos address of spheres 1..3   [8..10] dof address of spheres 1..3
 *   [11] number of muscle nodes n, then for each node: [12+2k] qpos address of its
 *        contractile-element joint (value = CE length), [13+2k] its arm (0 or 1)
 * numeric "mjswim_ctrl" (layout version 1):
 *   [0] 1 (layout version)   [1] w   [2] number of harmonics J   [3] number of actuators n
 *   then for each actuator: actuator id, c0, a_1, b_1, ..., a_J, b_J
 * userdata [0..3] (written, never read, by the callbacks; 0 = no error):
 *   [0] error code (1 non-finite state, 2 sphere overlap or disorder, 3 mobility not positive
 *       definite, 4 contractile element length <= 0, 5 series spring length <= 0, 6 a sphere
 *       moves more than its radius in one step)
 *   [1] time of the first error   [2] arm (0 or 1) or -1   [3] offending value
 */
#include <math.h>
#include <string.h>
#include <mujoco/mujoco.h>

#define HYDRO_NAME "mjswim_hydro"
#define CTRL_NAME "mjswim_ctrl"

/* Looked up by hand rather than with mj_name2id so that the library needs no symbol from
 * libmujoco (it only reads mjModel/mjData through the shipped headers). */
static const mjtNum *numeric(const mjModel *m, const char *name, int *size) {
  for (int id = 0; id < m->nnumeric; id++) {
    if (strcmp(m->names + m->name_numericadr[id], name) == 0) {
      *size = m->numeric_size[id];
      return m->numeric_data + m->numeric_adr[id];
    }
  }
  return NULL;
}

static void flag(const mjModel *m, mjData *d, int code, int arm, mjtNum value) {
  if (m->nuserdata < 4 || d->userdata[0] != 0) return;  /* keep the first error */
  d->userdata[0] = code;
  d->userdata[1] = d->time;
  d->userdata[2] = arm;
  d->userdata[3] = value;
}

/* Pair mobility along the line of centres, as hydro.pair_mobility. */
static mjtNum pair(mjtNum r, mjtNum a, mjtNum mu, int model) {
  const mjtNum c = 1.0 / (4.0 * mjPI * mu);
  if (model == 1) return c / r;
  if (model == 2) return c * (1.0 / r - 2.0 * a * a / (3.0 * r * r * r));
  return 0.0;
}

MJAPI void mjswim_passive(const mjModel *m, mjData *d) {
  int size = 0;
  const mjtNum *h = numeric(m, HYDRO_NAME, &size);
  if (!h || size < 12 || h[0] != 1.0) return;
  const mjtNum a = h[1], mu = h[2], b0 = h[4];
  const int model = (int)h[3];
  for (int i = 0; i < m->nq; i++)
    if (!isfinite(d->qpos[i])) { flag(m, d, 1, -1, d->qpos[i]); return; }
  for (int i = 0; i < m->nv; i++)
    if (!isfinite(d->qvel[i])) { flag(m, d, 1, -1, d->qvel[i]); return; }
  mjtNum x[3], v[3];
  for (int i = 0; i < 3; i++) {
    x[i] = d->qpos[(int)h[5 + i]];
    v[i] = d->qvel[(int)h[8 + i]];
  }
  /* A sphere that moves more than its radius in one step is a numerical instability, not
   * physics (swimming speeds are far below a / dt): report it before it shows as an overlap. */
  for (int i = 0; i < 3; i++)
    if (fabs(v[i]) * m->opt.timestep > a) { flag(m, d, 6, -1, v[i]); return; }
  const mjtNum L1 = x[1] - x[0], L2 = x[2] - x[1];
  if (L1 < 2.0 * a) { flag(m, d, 2, 0, L1); return; }
  if (L2 < 2.0 * a) { flag(m, d, 2, 1, L2); return; }
  const int nnode = (int)h[11];
  for (int k = 0; k < nnode && 13 + 2 * k < size; k++) {
    const mjtNum ce = d->qpos[(int)h[12 + 2 * k]];
    const int arm = (int)h[13 + 2 * k];
    const mjtNum L = arm == 0 ? L1 : L2;
    if (!(ce > 0.0)) { flag(m, d, 4, arm, ce); return; }
    if (!(L - ce > 0.0)) { flag(m, d, 5, arm, L - ce); return; }
  }
  /* Mobility M (symmetric 3x3, eqs. oseen1-oseen3) and its Cholesky factor. */
  const mjtNum s = 1.0 / (6.0 * mjPI * mu * a);
  const mjtNum m12 = pair(L1, a, mu, model), m23 = pair(L2, a, mu, model);
  const mjtNum m13 = pair(L1 + L2, a, mu, model);
  const mjtNum l11 = sqrt(s);
  const mjtNum l21 = m12 / l11, l31 = m13 / l11;
  const mjtNum p22 = s - l21 * l21;
  if (!(p22 > 0.0)) { flag(m, d, 3, -1, p22); return; }
  const mjtNum l22 = sqrt(p22);
  const mjtNum l32 = (m23 - l31 * l21) / l22;
  const mjtNum p33 = s - l31 * l31 - l32 * l32;
  if (!(p33 > 0.0)) { flag(m, d, 3, -1, p33); return; }
  const mjtNum l33 = sqrt(p33);
  /* y = M^-1 v = R v by forward and back substitution. */
  const mjtNum z1 = v[0] / l11;
  const mjtNum z2 = (v[1] - l21 * z1) / l22;
  const mjtNum z3 = (v[2] - l31 * z1 - l32 * z2) / l33;
  const mjtNum y3 = z3 / l33;
  const mjtNum y2 = (z2 - l32 * y3) / l22;
  const mjtNum y1 = (z1 - l21 * y2 - l31 * y3) / l11;
  const mjtNum y[3] = {y1, y2, y3};
  for (int i = 0; i < 3; i++) d->qfrc_passive[(int)h[8 + i]] += -y[i] + b0 * v[i];
}

MJAPI void mjswim_control(const mjModel *m, mjData *d) {
  int size = 0;
  const mjtNum *c = numeric(m, CTRL_NAME, &size);
  if (!c || size < 4 || c[0] != 1.0) return;
  const mjtNum w = c[1];
  const int J = (int)c[2], n = (int)c[3], stride = 2 + 2 * J;
  if (4 + n * stride > size) return;
  for (int k = 0; k < n; k++) {
    const mjtNum *row = c + 4 + k * stride;
    const int id = (int)row[0];
    if (id < 0 || id >= m->nu) continue;
    mjtNum u = row[1];
    for (int j = 1; j <= J; j++) {
      const mjtNum phase = j * w * d->time;
      u += row[2 * j] * sin(phase) + row[2 * j + 1] * cos(phase);
    }
    d->ctrl[id] = u;
  }
}
