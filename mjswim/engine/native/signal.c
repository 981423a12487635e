/*
 * mjswim.signal (actuator): force = c0 + sum_j a_j sin(j omega t) + b_j cos(j omega t) on every
 * actuator of the instance (the active tension eps sigma~(t) of mjswim.forcing.Forcing, or a
 * servo's feed-forward).  No state.
 */
#include "common.h"

typedef struct {
  Fourier f;
  int nact;
  int* act;
} Signal;

static void signal_free(Signal* s) {
  if (!s) return;
  free_fourier(&s->f);
  free(s->act);
  free(s);
}

static int signal_init(const mjModel* m, mjData* d, int instance) {
  const char* P = MJSWIM_SIGNAL_NAME;
  const char* attrs[] = {MJSWIM_SIGNAL_ATTRIBUTES};
  mjswim_clear_init_error();
  if (check_abi(P, m, instance)) return -1;
  Signal* s = (Signal*)calloc(1, sizeof(Signal));
  if (!s) return fail(P, m, instance, "out of memory");
  if (read_fourier(P, m, instance, attrs[MJSWIM_SIGNAL_C0], attrs[MJSWIM_SIGNAL_OMEGA],
                   attrs[MJSWIM_SIGNAL_HARMONICS], &s->f) ||
      (s->nact = plugin_actuators(m, instance, &s->act)) < 0 ||
      check_actuators(P, m, instance, s->act, s->nact, 0)) {
    signal_free(s);
    return -1;
  }
  d->plugin_data[instance] = (uintptr_t)s;
  return 0;
}

static void signal_destroy(mjData* d, int instance) {
  signal_free((Signal*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void signal_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  const Signal* s = (const Signal*)d->plugin_data[instance];
  if (!s) return;
  const mjtNum u = fourier(&s->f, d->time);
  for (int k = 0; k < s->nact; k++) d->actuator_force[m->actuator_outadr[s->act[k]]] = u;
}

static int signal_nstate(const mjModel* m, int instance) {
  (void)m;
  (void)instance;
  return MJSWIM_SIGNAL_NSTATE;
}

void register_signal(void) {
  static const char* attributes[] = {MJSWIM_SIGNAL_ATTRIBUTES};
  mjpPlugin p;
  mjp_defaultPlugin(&p);
  p.name = MJSWIM_SIGNAL_NAME;
  p.capabilityflags |= mjPLUGIN_ACTUATOR;
  p.nattribute = MJSWIM_SIGNAL_NATTRIBUTE;
  p.attributes = attributes;
  p.nstate = signal_nstate;
  p.init = signal_init;
  p.destroy = signal_destroy;
  p.reset = reset_state;
  p.compute = signal_compute;
  mjp_registerPlugin(&p);
}
