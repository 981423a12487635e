/*
 * mjswim.bend (passive force): bending springs, exactly mjswim.swimmers.BendSpec.forces.  A bend
 * (i, j, k) at sphere j, between the directions u = x_i - x_j and w = x_k - x_j, has the energy
 * k_b (1 + cos theta), cos theta = u.w / (|u| |w|): zero when the three centres are in a
 * straight line, (k_b / 2) phi^2 for a small bend phi = pi - theta.  Its forces, minus the
 * gradient, with e_u = u / |u|, e_w = w / |w|, c = e_u . e_w,
 *
 *   f_i = -k_b (e_w - c e_u) / |u|,  f_k = -k_b (e_u - c e_w) / |w|,  f_j = -(f_i + f_k),
 *
 * enter qfrc_passive through each body's translational Jacobian at its frame origin (as
 * mjswim.hydro's do).  A bend whose centres coincide (an overlap, which mjswim.hydro reports)
 * adds nothing.  No state.
 */
#include "common.h"

typedef struct {
  int n;              /* bodies */
  int* body;          /* (n) body ids */
  int* chainadr;      /* (n+1) body b's dofs are chain[chainadr[b] .. chainadr[b+1]-1] */
  int* chain;
  mjtNum* jac;        /* (3 x nchain) translational Jacobian columns, chain order */
  int nbend;
  int* ijk;           /* (3 nbend) the bends' spheres, indices into body */
  mjtNum* k;          /* (nbend) stiffness k_b */
  mjtNum* f;          /* (3n) work: the forces on the bodies */
} Bend;

static void bend_free(Bend* b) {
  if (!b) return;
  void* buffers[] = {b->body, b->chainadr, b->chain, b->jac, b->ijk, b->k, b->f};
  for (size_t k = 0; k < sizeof(buffers) / sizeof(buffers[0]); k++) free(buffers[k]);
  free(b);
}

static int bend_read(const mjModel* m, int instance, Bend* b) {
  const char* P = MJSWIM_BEND_NAME;
  const char* attrs[] = {MJSWIM_BEND_ATTRIBUTES};
  const char* bodies = config(m, instance, attrs[MJSWIM_BEND_BODIES]);
  b->n = count_tokens(bodies);
  if (b->n < 3) {
    return fail(P, m, instance, "attribute 'bodies' must name at least three sphere bodies, "
                "got %d", b->n);
  }
  const int n = b->n;
  b->body = (int*)malloc(sizeof(int) * n);
  b->chainadr = (int*)malloc(sizeof(int) * (n + 1));
  b->f = (mjtNum*)malloc(sizeof(mjtNum) * 3 * n);
  if (!b->body || !b->chainadr || !b->f) return fail(P, m, instance, "out of memory");
  if (read_bodies(P, m, instance, bodies, n, b->body, b->chainadr, &b->chain, &b->jac)) return -1;

  /* bends: triples of indices into bodies */
  const char* bends = config(m, instance, attrs[MJSWIM_BEND_BENDS]);
  const int count = count_tokens(bends);
  if (count == 0 || count % 3) {
    return fail(P, m, instance, "attribute 'bends' must be triples 'i j k' of indices into "
                "'bodies' (the bend at j), got %d numbers", count);
  }
  b->nbend = count / 3;
  b->ijk = (int*)malloc(sizeof(int) * count);
  b->k = (mjtNum*)malloc(sizeof(mjtNum) * b->nbend);
  mjtNum* flat = (mjtNum*)malloc(sizeof(mjtNum) * count);
  if (!b->ijk || !b->k || !flat) {
    free(flat);
    return fail(P, m, instance, "out of memory");
  }
  const int parsed = parse_numbers(bends, flat, count);
  for (int t = 0; t < count; t++) {
    const mjtNum v = flat[t];
    if (parsed != count || v != floor(v) || v < 0 || v >= n) {
      free(flat);
      return fail(P, m, instance, "attribute 'bends'=\"%s\": every entry must be an index "
                  "0 .. %d into 'bodies'", bends, n - 1);
    }
    b->ijk[t] = (int)v;
  }
  free(flat);
  for (int t = 0; t < b->nbend; t++) {
    const int* e = b->ijk + 3 * t;
    if (e[0] == e[1] || e[1] == e[2] || e[0] == e[2]) {
      return fail(P, m, instance, "attribute 'bends': bend %d (%d %d %d) must join three "
                  "different bodies", t, e[0], e[1], e[2]);
    }
  }
  return read_per_sphere(P, m, instance, attrs[MJSWIM_BEND_STIFFNESS], b->nbend, NAN, 0.0, 1,
                         b->k);
}

static int bend_init(const mjModel* m, mjData* d, int instance) {
  mjswim_clear_init_error();
  if (check_abi(MJSWIM_BEND_NAME, m, instance)) return -1;
  Bend* b = (Bend*)calloc(1, sizeof(Bend));
  if (!b) return fail(MJSWIM_BEND_NAME, m, instance, "out of memory");
  if (bend_read(m, instance, b)) {
    bend_free(b);
    return -1;
  }
  d->plugin_data[instance] = (uintptr_t)b;
  return 0;
}

static void bend_destroy(mjData* d, int instance) {
  bend_free((Bend*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void bend_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  Bend* b = (Bend*)d->plugin_data[instance];
  if (!b) return;
  mjtNum* f = b->f;
  memset(f, 0, sizeof(mjtNum) * 3 * b->n);
  for (int t = 0; t < b->nbend; t++) {
    const int i = b->ijk[3 * t], j = b->ijk[3 * t + 1], k = b->ijk[3 * t + 2];
    const mjtNum* xi = d->xpos + 3 * b->body[i];
    const mjtNum* xj = d->xpos + 3 * b->body[j];
    const mjtNum* xk = d->xpos + 3 * b->body[k];
    const mjtNum u[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
    const mjtNum w[3] = {xk[0] - xj[0], xk[1] - xj[1], xk[2] - xj[2]};
    const mjtNum lu = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    const mjtNum lw = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    if (!(lu > 0 && lw > 0)) continue;
    const mjtNum eu[3] = {u[0] / lu, u[1] / lu, u[2] / lu};
    const mjtNum ew[3] = {w[0] / lw, w[1] / lw, w[2] / lw};
    const mjtNum c = eu[0] * ew[0] + eu[1] * ew[1] + eu[2] * ew[2];
    const mjtNum kb = b->k[t];
    for (int p = 0; p < 3; p++) {
      const mjtNum gi = (ew[p] - c * eu[p]) / lu;  /* d(cos theta)/dx_i */
      const mjtNum gk = (eu[p] - c * ew[p]) / lw;  /* d(cos theta)/dx_k */
      f[3 * i + p] += -kb * gi;
      f[3 * k + p] += -kb * gk;
      f[3 * j + p] += kb * (gi + gk);
    }
  }
  for (int s = 0; s < b->n; s++) {
    const mjtNum* fs = f + 3 * s;
    if (fs[0] == 0 && fs[1] == 0 && fs[2] == 0) continue;
    const int c0 = b->chainadr[s], nc = b->chainadr[s + 1] - c0;
    chain_jacobian(m, d, b->body[s], b->chain + c0, nc, b->jac);
    for (int c = 0; c < nc; c++) {
      const mjtNum* J = b->jac + 3 * c;
      d->qfrc_passive[b->chain[c0 + c]] += J[0] * fs[0] + J[1] * fs[1] + J[2] * fs[2];
    }
  }
}

static int bend_nstate(const mjModel* m, int instance) {
  (void)m;
  (void)instance;
  return MJSWIM_BEND_NSTATE;
}

void register_bend(void) {
  static const char* attributes[] = {MJSWIM_BEND_ATTRIBUTES};
  mjpPlugin p;
  mjp_defaultPlugin(&p);
  p.name = MJSWIM_BEND_NAME;
  p.capabilityflags |= mjPLUGIN_PASSIVE;
  p.nattribute = MJSWIM_BEND_NATTRIBUTE;
  p.attributes = attributes;
  p.nstate = bend_nstate;
  p.init = bend_init;
  p.destroy = bend_destroy;
  p.reset = reset_state;
  p.compute = bend_compute;
  mjp_registerPlugin(&p);
}
