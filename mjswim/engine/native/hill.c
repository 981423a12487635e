/*
 * mjswim.hill (actuator, one activation act = CE length c): the paper's Hill muscle on a tendon
 * of length L: tension tau = K (L - c - s0), force -tau, and
 * act_dot = (tau - sigma(t) - kp (c - c0)) / B (paper, eqs. ODE3-ODE4), sigma(t) a Fourier
 * series.  The first error (a CE or series-spring length <= 0) is recorded in the instance's
 * plugin state (common.h); after it the instance adds no force and no activation rate.
 */
#include "common.h"

typedef struct {
  mjtNum K, kp, B, s0, c0;
  Fourier sigma;
  int nact;
  int* act;
} Hill;

static void hill_free(Hill* h) {
  if (!h) return;
  free_fourier(&h->sigma);
  free(h->act);
  free(h);
}

static int hill_read(const mjModel* m, int instance, Hill* h) {
  const char* P = MJSWIM_HILL_NAME;
  const char* attrs[] = {MJSWIM_HILL_ATTRIBUTES};
  struct { int attr; mjtNum dflt; int strict; mjtNum* out; } params[] = {
    {MJSWIM_HILL_K, NAN, 1, &h->K},
    {MJSWIM_HILL_KP, 0.0, 0, &h->kp},
    {MJSWIM_HILL_B, NAN, 1, &h->B},
    {MJSWIM_HILL_S0, NAN, 0, &h->s0},
    {MJSWIM_HILL_C0, NAN, 0, &h->c0},
  };
  for (size_t k = 0; k < sizeof(params) / sizeof(params[0]); k++) {
    const char* attr = attrs[params[k].attr];
    if (read_scalar(P, m, instance, attr, params[k].dflt, params[k].out)) return -1;
    const mjtNum v = *params[k].out;
    if (params[k].strict ? !(v > 0) : !(v >= 0)) {
      return fail(P, m, instance, "attribute '%s': %g must be %s 0", attr, v,
                  params[k].strict ? ">" : ">=");
    }
  }
  if (read_fourier(P, m, instance, attrs[MJSWIM_HILL_SIGMA0], attrs[MJSWIM_HILL_OMEGA],
                   attrs[MJSWIM_HILL_SIGMA_HARMONICS], &h->sigma)) {
    return -1;
  }
  if ((h->nact = plugin_actuators(m, instance, &h->act)) < 0) {
    return fail(P, m, instance, "out of memory");
  }
  return check_actuators(P, m, instance, h->act, h->nact, 1);
}

static int hill_init(const mjModel* m, mjData* d, int instance) {
  mjswim_clear_init_error();
  if (check_abi(MJSWIM_HILL_NAME, m, instance)) return -1;
  Hill* h = (Hill*)calloc(1, sizeof(Hill));
  if (!h) return fail(MJSWIM_HILL_NAME, m, instance, "out of memory");
  if (hill_read(m, instance, h)) {
    hill_free(h);
    return -1;
  }
  d->plugin_data[instance] = (uintptr_t)h;
  return 0;
}

static void hill_destroy(mjData* d, int instance) {
  hill_free((Hill*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

/* Tension of actuator u, after the checks (4), (5); 0 with *ok = 0 if one fails. */
static mjtNum hill_tension(const mjModel* m, mjData* d, const Hill* h, mjtNum* st, int u,
                           int* ok) {
  const mjtNum c = d->act[m->actuator_actadr[u]];
  const mjtNum L = d->actuator_length[m->actuator_outadr[u]];
  *ok = 0;
  if (st[MJSWIM_STATE_CODE] != 0) return 0;
  if (!(c > 0)) { record(st, d, MJSWIM_ERR_CE_LENGTH, u, -1, c); return 0; }
  if (!(L - c > 0)) { record(st, d, MJSWIM_ERR_SERIES_LENGTH, u, -1, L - c); return 0; }
  *ok = 1;
  return h->K * (L - c - h->s0);
}

/* CE force balance tau = sigma + B c' + kp (c - c0) (eqs. ODE3-ODE4) */
static void hill_act_dot(const mjModel* m, mjData* d, int instance) {
  const Hill* h = (const Hill*)d->plugin_data[instance];
  if (!h) return;
  mjtNum* st = state_of(m, d, instance);
  const mjtNum sigma = fourier(&h->sigma, d->time);
  for (int k = 0; k < h->nact; k++) {
    const int u = h->act[k], adr = m->actuator_actadr[u];
    int ok;
    const mjtNum tau = hill_tension(m, d, h, st, u, &ok);
    d->act_dot[adr] = ok ? (tau - sigma - h->kp * (d->act[adr] - h->c0)) / h->B : 0.0;
  }
}

static void hill_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  const Hill* h = (const Hill*)d->plugin_data[instance];
  if (!h) return;
  mjtNum* st = state_of(m, d, instance);
  for (int k = 0; k < h->nact; k++) {
    const int u = h->act[k];
    int ok;
    const mjtNum tau = hill_tension(m, d, h, st, u, &ok);
    /* a positive tension pulls the two ends of the tendon together */
    d->actuator_force[m->actuator_outadr[u]] = ok ? -tau : 0.0;
  }
}

static int hill_nstate(const mjModel* m, int instance) {
  (void)m;
  (void)instance;
  return MJSWIM_HILL_NSTATE;
}

void register_hill(void) {
  static const char* attributes[] = {MJSWIM_HILL_ATTRIBUTES};
  mjpPlugin p;
  mjp_defaultPlugin(&p);
  p.name = MJSWIM_HILL_NAME;
  p.capabilityflags |= mjPLUGIN_ACTUATOR;
  p.nattribute = MJSWIM_HILL_NATTRIBUTE;
  p.attributes = attributes;
  p.nstate = hill_nstate;
  p.init = hill_init;
  p.destroy = hill_destroy;
  p.reset = reset_state;
  p.compute = hill_compute;
  p.actuator_act_dot = hill_act_dot;
  mjp_registerPlugin(&p);
}
