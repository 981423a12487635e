/*
 * The MuJoCo engine plugins of mjswim (C99; only the headers and libmujoco of the installed
 * mujoco wheel, plus the generated mjswim_layout.h).
 *
 *   mjswim.hydro   (passive force) the hydrodynamic force on N spheres in 3D, exactly
 *                  mjswim.hydro.drag_forces: the 3x3-block mobility M (Oseen, RPY for unequal
 *                  radii, or Stokes) of the sphere centres, f = -(M^-1 v) by a Cholesky solve
 *                  every step, plus b0_i v_i (the part of the isolated drag the model carries as
 *                  implicit joint damping), entered into qfrc_passive through each body's
 *                  translational Jacobian at its frame origin.
 *   mjswim.signal  (actuator) force = c0 + sum_j a_j sin(j omega t) + b_j cos(j omega t).
 *   mjswim.hill    (actuator, one activation act = CE length c) the paper's Hill muscle on a
 *                  tendon of length L: tension tau = K (L - c - s0), force -tau, and
 *                  act_dot = (tau - sigma(t) - kp (c - c0)) / B (paper, eqs. ODE3-ODE4).
 *
 * Names, config attributes, the plugin-state layout, the error codes and the mobility codes come
 * from mjswim_layout.h, generated from the table in mjswim/plugin.py.
 *
 * Thread safety: the config is parsed at init into data owned by that mjData
 * (d->plugin_data), together with the work buffers; the step writes only into its own mjData.
 * The first error is recorded in the instance's plugin state [code, time, i, j, value], which
 * reset zeroes and mj_getState / mujoco.rollout carry with the rest of the state; after it the
 * instance adds no force (hydro) or no force and no activation rate (hill).
 */
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "mjswim_layout.h"

#if defined(__GNUC__) || defined(__clang__)
#define MJSWIM_EXPORT __attribute__((visibility("default")))
#define MJSWIM_THREAD __thread
#define MJSWIM_INLINE __attribute__((always_inline)) inline
#else
#define MJSWIM_EXPORT
#define MJSWIM_THREAD
#define MJSWIM_INLINE inline
#endif

/*---------------------------------- init errors ----------------------------------------------*/

/* Why the last init in this thread failed: MuJoCo only reports "plugin->init failed for plugin
 * id k", so the reason is also kept here for mjswim.plugin.make_data to raise. */
static MJSWIM_THREAD char init_error[1024];

MJSWIM_EXPORT const char* mjswim_init_error(void) { return init_error; }
MJSWIM_EXPORT void mjswim_clear_init_error(void) { init_error[0] = '\0'; }
MJSWIM_EXPORT int mjswim_header_version(void) { return mjVERSION_HEADER; }
MJSWIM_EXPORT const char* mjswim_layout_digest(void) { return MJSWIM_LAYOUT_DIGEST; }

MJSWIM_EXPORT int mjswim_plugin_slot(const char* name) {
  int slot = -1;
  return mjp_getPlugin(name, &slot) ? slot : -1;
}

static const char* instance_name(const mjModel* m, int instance) {
  const char* name = mj_id2name(m, mjOBJ_PLUGIN, instance);
  return name && name[0] ? name : "(unnamed)";
}

/* Record why init failed (also as a MuJoCo warning); -1 for init to return. */
static int fail(const char* plugin, const mjModel* m, int instance, const char* fmt, ...) {
  char detail[768];
  va_list args;
  va_start(args, fmt);
  vsnprintf(detail, sizeof(detail), fmt, args);
  va_end(args);
  snprintf(init_error, sizeof(init_error), "%s instance %s: %s", plugin,
           instance_name(m, instance), detail);
  mju_warning("%s", init_error);
  return -1;
}

/* The library must run against the MuJoCo it was compiled for: mjModel, mjData and mjpPlugin
 * change layout between versions. */
static int abi_mismatch(void) { return mj_version() != mjVERSION_HEADER; }

static int check_abi(const char* plugin, const mjModel* m, int instance) {
  if (abi_mismatch()) {
    return fail(plugin, m, instance, "compiled against MuJoCo headers %d but running with MuJoCo "
                "library %d (%s); rebuild the plugin (mjswim.plugin.build) for this MuJoCo",
                mjVERSION_HEADER, mj_version(), mj_versionString());
  }
  return 0;
}

/*---------------------------------- config parsing -------------------------------------------*/

/* Count the whitespace-separated tokens of s. */
static int count_tokens(const char* s) {
  int n = 0;
  while (*s) {
    while (*s && isspace((unsigned char)*s)) s++;
    if (!*s) break;
    n++;
    while (*s && !isspace((unsigned char)*s)) s++;
  }
  return n;
}

/* Copy the next token of *s into buf (size bufsize, truncated if longer) and advance *s past
 * it: 1, or 0 if there is none, or -1 if it was too long. */
static int next_token(const char** s, char* buf, int bufsize) {
  const char* p = *s;
  while (*p && isspace((unsigned char)*p)) p++;
  buf[0] = '\0';
  if (!*p) return 0;
  int len = 0;
  while (p[len] && !isspace((unsigned char)p[len])) len++;
  *s = p + len;
  const int copy = len < bufsize ? len : bufsize - 1;
  memcpy(buf, p, copy);
  buf[copy] = '\0';
  return len < bufsize ? 1 : -1;
}

/* Parse every token of s as a finite number into out (room for max); the count, or -1 on a
 * token that is not a finite number, or -2 if there are more than max. */
static int parse_numbers(const char* s, mjtNum* out, int max) {
  int n = 0, status;
  char token[128];
  while ((status = next_token(&s, token, sizeof(token))) != 0) {
    char* end = NULL;
    double v = strtod(token, &end);
    if (status < 0 || end == token || *end != '\0' || !isfinite(v)) return -1;
    if (n >= max) return -2;
    out[n++] = v;
  }
  return n;
}

static const char* config(const mjModel* m, int instance, const char* attribute) {
  const char* value = mj_getPluginConfig(m, instance, attribute);
  return value ? value : "";
}

static int is_blank(const char* s) { return count_tokens(s) == 0; }

/* One number: the attribute's value, or dflt if absent (required: dflt = NAN). */
static int read_scalar(const char* plugin, const mjModel* m, int instance, const char* attribute,
                       mjtNum dflt, mjtNum* out) {
  const char* s = config(m, instance, attribute);
  if (is_blank(s)) {
    if (isnan(dflt)) return fail(plugin, m, instance, "attribute '%s' is required", attribute);
    *out = dflt;
    return 0;
  }
  if (parse_numbers(s, out, 1) != 1) {
    return fail(plugin, m, instance, "attribute '%s'=\"%s\" must be one finite number",
                attribute, s);
  }
  return 0;
}

/* One number or n numbers (a scalar is broadcast), each >= lower (> lower if strict). */
static int read_per_sphere(const char* plugin, const mjModel* m, int instance,
                           const char* attribute, int n, mjtNum dflt, mjtNum lower, int strict,
                           mjtNum* out) {
  const char* s = config(m, instance, attribute);
  int count;
  if (is_blank(s)) {
    if (isnan(dflt)) return fail(plugin, m, instance, "attribute '%s' is required", attribute);
    out[0] = dflt;
    count = 1;
  } else {
    count = parse_numbers(s, out, n);
    if (count != 1 && count != n) {
      return fail(plugin, m, instance, "attribute '%s'=\"%s\" must be one finite number or %d "
                  "(one per body)", attribute, s, n);
    }
  }
  for (int i = 1; i < n && count == 1; i++) out[i] = out[0];
  for (int i = 0; i < n; i++) {
    if (strict ? !(out[i] > lower) : !(out[i] >= lower)) {
      return fail(plugin, m, instance, "attribute '%s': value %g must be %s %g", attribute,
                  out[i], strict ? ">" : ">=", lower);
    }
  }
  return 0;
}

/*---------------------------------- Fourier series -------------------------------------------*/

typedef struct {
  mjtNum c0, omega;
  int n;
  int* j;
  mjtNum *a, *b;
} Fourier;

/* c0 from attribute c0_attr (default 0), omega (default 1), harmonics "j a_j b_j ...". */
static int read_fourier(const char* plugin, const mjModel* m, int instance, const char* c0_attr,
                        const char* omega_attr, const char* harmonics_attr, Fourier* f) {
  memset(f, 0, sizeof(*f));
  if (read_scalar(plugin, m, instance, c0_attr, 0.0, &f->c0)) return -1;
  if (read_scalar(plugin, m, instance, omega_attr, 1.0, &f->omega)) return -1;
  const char* s = config(m, instance, harmonics_attr);
  int count = count_tokens(s);
  if (count % 3) {
    return fail(plugin, m, instance, "attribute '%s' must be triples 'j a_j b_j', got %d numbers",
                harmonics_attr, count);
  }
  f->n = count / 3;
  mjtNum* flat = (mjtNum*)malloc(sizeof(mjtNum) * (count ? count : 1));
  f->j = (int*)malloc(sizeof(int) * (f->n ? f->n : 1));
  f->a = (mjtNum*)malloc(sizeof(mjtNum) * (f->n ? f->n : 1));
  f->b = (mjtNum*)malloc(sizeof(mjtNum) * (f->n ? f->n : 1));
  if (!flat || !f->j || !f->a || !f->b) {
    free(flat);
    return fail(plugin, m, instance, "out of memory");
  }
  if (parse_numbers(s, flat, count) != count) {
    free(flat);
    return fail(plugin, m, instance, "attribute '%s'=\"%s\" must be finite numbers",
                harmonics_attr, s);
  }
  for (int k = 0; k < f->n; k++) {
    mjtNum j = flat[3 * k];
    if (!(j >= 1) || j != floor(j) || j > 1e6) {
      free(flat);
      return fail(plugin, m, instance, "attribute '%s': harmonic index %g must be an integer "
                  ">= 1", harmonics_attr, j);
    }
    f->j[k] = (int)j;
    f->a[k] = flat[3 * k + 1];
    f->b[k] = flat[3 * k + 2];
  }
  free(flat);
  return 0;
}

static void free_fourier(Fourier* f) {
  free(f->j);
  free(f->a);
  free(f->b);
}

static mjtNum fourier(const Fourier* f, mjtNum t) {
  mjtNum u = f->c0;
  for (int k = 0; k < f->n; k++) {
    const mjtNum phase = f->j[k] * f->omega * t;
    u += f->a[k] * sin(phase) + f->b[k] * cos(phase);
  }
  return u;
}

/*---------------------------------- plugin state ---------------------------------------------*/

static mjtNum* state_of(const mjModel* m, mjData* d, int instance) {
  return d->plugin_state + m->plugin_stateadr[instance];
}

static void reset_state(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)plugin_data;
  mju_zero(plugin_state, m->plugin_statenum[instance]);
}

/* Keep the first error only. */
static void record(mjtNum* st, const mjData* d, int code, int i, int j, mjtNum value) {
  if (st[MJSWIM_STATE_CODE] != 0) return;
  st[MJSWIM_STATE_CODE] = code;
  st[MJSWIM_STATE_TIME] = d->time;
  st[MJSWIM_STATE_I] = i;
  st[MJSWIM_STATE_J] = j;
  st[MJSWIM_STATE_VALUE] = value;
}

/* The actuators driven by instance (count; ids into *ids, malloc'ed). */
static int plugin_actuators(const mjModel* m, int instance, int** ids) {
  int n = 0;
  for (int i = 0; i < m->nactuator; i++) n += m->actuator_plugin[i] == instance;
  *ids = (int*)malloc(sizeof(int) * (n ? n : 1));
  if (!*ids) return -1;
  n = 0;
  for (int i = 0; i < m->nactuator; i++) {
    if (m->actuator_plugin[i] == instance) (*ids)[n++] = i;
  }
  return n;
}

/* Every actuator of the instance has one force output and actnum activations. */
static int check_actuators(const char* plugin, const mjModel* m, int instance, const int* ids,
                           int n, int actnum) {
  if (n == 0) {
    return fail(plugin, m, instance, "no actuator uses this instance: add <plugin instance=\"%s\" "
                "joint=... or tendon=.../> to <actuator>", instance_name(m, instance));
  }
  for (int k = 0; k < n; k++) {
    const int u = ids[k];
    if (m->actuator_outnum[u] != 1) {
      return fail(plugin, m, instance, "actuator %d has %d force outputs: use a scalar "
                  "transmission (slide or hinge joint, or tendon)", u, m->actuator_outnum[u]);
    }
    if (m->actuator_actnum[u] != actnum || m->actuator_dyntype[u] != mjDYN_NONE) {
      return fail(plugin, m, instance, "actuator %d has %d activations: add actdim=\"%d\" (and "
                  "no dyntype) to its <plugin> element", u, m->actuator_actnum[u], actnum);
    }
  }
  return 0;
}

/*---------------------------------- mjswim.hydro ---------------------------------------------*/

typedef struct {
  int n;              /* spheres */
  int mobility;       /* MJSWIM_MOBILITY_* */
  mjtNum mu;
  int* body;          /* (n) body ids */
  mjtNum* a;          /* (n) radii */
  mjtNum* b0;         /* (n) drag carried as joint damping */
  mjtNum* self;       /* (n) self mobility 1 / (6 pi mu a_i) */
  mjtNum c;           /* 1 / (8 pi mu) */
  int* chainadr;      /* (n+1) sphere i's dofs are chain[chainadr[i] .. chainadr[i+1]-1] */
  int* chain;         /* the dofs that move each sphere centre (its Jacobian's nonzero columns) */
  int* slide;         /* (n) the joint of sphere i's one slide dof, if that is all that moves it,
                       * else -1: its Jacobian is that joint's axis */
  int all_slide;      /* every sphere is moved by one slide joint alone */
  int nnode;
  int* node_qpos;     /* (nnode) qpos address of the CE slide joint */
  int* node_a;        /* (nnode) body ids of the two ends */
  int* node_b;
  /* work buffers, sized at init */
  mjtNum* x;          /* (3n) positions */
  mjtNum* v;          /* (3n) velocities */
  mjtNum* y;          /* (3n) M^-1 v */
  mjtNum* jac;        /* (3 x nchain) translational Jacobian columns, chain order */
  mjtNum* M;          /* (3n x 3n) mobility, then its Cholesky factor (lower triangle) */
  mjtNum* xl;         /* (n) on a line: positions along it */
  mjtNum* vl;         /* (n) on a line: velocities along it, then M^-1 v along it */
  mjtNum* jl;         /* (n) on a line: the Jacobian entry of sphere i's slide dof */
  mjtNum* invd;       /* (3n) reciprocals of the Cholesky pivots */
  mjtNum* w;          /* (3n) Cholesky work row */
} Hydro;

static void hydro_free(Hydro* h) {
  if (!h) return;
  void* buffers[] = {h->body, h->a, h->b0, h->self, h->chainadr, h->chain, h->slide,
                     h->node_qpos, h->node_a, h->node_b, h->x, h->v, h->y, h->jac, h->M, h->xl,
                     h->vl, h->jl, h->invd, h->w};
  for (size_t k = 0; k < sizeof(buffers) / sizeof(buffers[0]); k++) free(buffers[k]);
  free(h);
}

static int body_id(const mjModel* m, const char* name) {
  int id = mj_name2id(m, mjOBJ_BODY, name);
  return id > 0 ? id : -1;  /* the world body cannot move */
}

/* The dofs whose columns of the body's translational Jacobian can be nonzero, in the order
 * mj_jac visits them (the ancestor chain of the body's last dof); their count. */
static int body_chain(const mjModel* m, int body, int* out) {
  const int weld = m->body_weldid[body];
  int n = 0;
  if (m->body_dofnum[weld] == 0) return 0;
  for (int i = m->body_dofadr[weld] + m->body_dofnum[weld] - 1; i >= 0; i = m->dof_parentid[i]) {
    if (out) out[n] = i;
    n++;
  }
  return n;
}

static int hydro_read(const mjModel* m, int instance, Hydro* h) {
  const char* P = MJSWIM_HYDRO_NAME;
  const char* attrs[] = {MJSWIM_HYDRO_ATTRIBUTES};
  char name[512];

  /* bodies */
  const char* bodies = config(m, instance, attrs[MJSWIM_HYDRO_BODIES]);
  h->n = count_tokens(bodies);
  if (h->n < 1) {
    return fail(P, m, instance, "attribute 'bodies' must name at least one sphere body");
  }
  const int n = h->n, n3 = 3 * n;
  mjtNum** nums[] = {&h->a, &h->b0, &h->self, &h->xl, &h->vl, &h->jl};
  for (size_t k = 0; k < sizeof(nums) / sizeof(nums[0]); k++) {
    *nums[k] = (mjtNum*)malloc(sizeof(mjtNum) * n);
  }
  mjtNum** nums3[] = {&h->x, &h->v, &h->y, &h->invd, &h->w};
  for (size_t k = 0; k < sizeof(nums3) / sizeof(nums3[0]); k++) {
    *nums3[k] = (mjtNum*)malloc(sizeof(mjtNum) * n3);
  }
  h->M = (mjtNum*)malloc(sizeof(mjtNum) * n3 * n3);
  h->body = (int*)malloc(sizeof(int) * n);
  h->slide = (int*)malloc(sizeof(int) * n);
  h->chainadr = (int*)malloc(sizeof(int) * (n + 1));
  if (!h->a || !h->b0 || !h->self || !h->xl || !h->vl || !h->jl || !h->x || !h->v || !h->y ||
      !h->invd || !h->w || !h->M || !h->body || !h->slide || !h->chainadr) {
    return fail(P, m, instance, "out of memory for %d spheres", n);
  }
  const char* s = bodies;
  h->chainadr[0] = 0;
  for (int i = 0; i < n; i++) {
    if (next_token(&s, name, sizeof(name)) <= 0 || (h->body[i] = body_id(m, name)) < 0) {
      return fail(P, m, instance, "attribute 'bodies': no movable body named '%s'", name);
    }
    for (int k = 0; k < i; k++) {
      if (h->body[k] == h->body[i]) {
        return fail(P, m, instance, "attribute 'bodies': body '%s' is given twice", name);
      }
    }
    h->chainadr[i + 1] = h->chainadr[i] + body_chain(m, h->body[i], NULL);
  }
  const int nchain = h->chainadr[n];
  h->chain = (int*)malloc(sizeof(int) * (nchain ? nchain : 1));
  h->jac = (mjtNum*)malloc(sizeof(mjtNum) * 3 * (nchain ? nchain : 1));
  if (!h->chain || !h->jac) return fail(P, m, instance, "out of memory for %d spheres", n);
  h->all_slide = 1;
  for (int i = 0; i < n; i++) {
    body_chain(m, h->body[i], h->chain + h->chainadr[i]);
    const int dof = h->chain[h->chainadr[i]];
    const int one = h->chainadr[i + 1] - h->chainadr[i] == 1;
    h->slide[i] = one && m->jnt_type[m->dof_jntid[dof]] == mjJNT_SLIDE ? m->dof_jntid[dof] : -1;
    h->all_slide &= h->slide[i] >= 0;
  }

  /* radius, viscosity, damping */
  if (read_per_sphere(P, m, instance, attrs[MJSWIM_HYDRO_RADIUS], n, NAN, 0.0, 1, h->a)) return -1;
  if (read_scalar(P, m, instance, attrs[MJSWIM_HYDRO_VISCOSITY], 1.0, &h->mu)) return -1;
  if (!(h->mu > 0)) {
    return fail(P, m, instance, "attribute 'viscosity': %g must be > 0", h->mu);
  }
  if (read_per_sphere(P, m, instance, attrs[MJSWIM_HYDRO_DAMPING], n, 0.0, 0.0, 0, h->b0)) {
    return -1;
  }
  h->c = 1.0 / (8.0 * mjPI * h->mu);
  for (int i = 0; i < n; i++) h->self[i] = 1.0 / (6.0 * mjPI * h->mu * h->a[i]);

  /* mobility */
  const char* names[] = {MJSWIM_MOBILITY_NAMES};
  const char* mob = config(m, instance, attrs[MJSWIM_HYDRO_MOBILITY]);
  h->mobility = -1;
  for (int k = 0; k < MJSWIM_NMOBILITY; k++) {
    if (strcmp(mob, names[k]) == 0) h->mobility = k;
  }
  if (h->mobility != MJSWIM_MOBILITY_OSEEN && h->mobility != MJSWIM_MOBILITY_RPY &&
      h->mobility != MJSWIM_MOBILITY_STOKES) {
    return fail(P, m, instance, "attribute 'mobility'=\"%s\": choose oseen, rpy or stokes", mob);
  }

  /* nodes */
  const char* nodes = config(m, instance, attrs[MJSWIM_HYDRO_NODES]);
  int count = count_tokens(nodes);
  if (count % 3) {
    return fail(P, m, instance, "attribute 'nodes' must be triples 'cejoint bodyA bodyB', got %d "
                "names", count);
  }
  h->nnode = count / 3;
  const int nn = h->nnode ? h->nnode : 1;
  h->node_qpos = (int*)malloc(sizeof(int) * nn);
  h->node_a = (int*)malloc(sizeof(int) * nn);
  h->node_b = (int*)malloc(sizeof(int) * nn);
  if (!h->node_qpos || !h->node_a || !h->node_b) return fail(P, m, instance, "out of memory");
  s = nodes;
  for (int k = 0; k < h->nnode; k++) {
    const int found = next_token(&s, name, sizeof(name)) > 0;
    const int jnt = found ? mj_name2id(m, mjOBJ_JOINT, name) : -1;
    if (jnt < 0 || m->jnt_type[jnt] != mjJNT_SLIDE) {
      return fail(P, m, instance, "attribute 'nodes': '%s' is not a slide joint (triple %d)",
                  name, k);
    }
    h->node_qpos[k] = m->jnt_qposadr[jnt];
    int* ends[2] = {h->node_a + k, h->node_b + k};
    for (int e = 0; e < 2; e++) {
      if (next_token(&s, name, sizeof(name)) <= 0 || (*ends[e] = body_id(m, name)) < 0) {
        return fail(P, m, instance, "attribute 'nodes': no movable body named '%s' (triple %d)",
                    name, k);
      }
    }
  }
  return 0;
}

static int hydro_init(const mjModel* m, mjData* d, int instance) {
  mjswim_clear_init_error();
  if (check_abi(MJSWIM_HYDRO_NAME, m, instance)) return -1;
  Hydro* h = (Hydro*)calloc(1, sizeof(Hydro));
  if (!h) return fail(MJSWIM_HYDRO_NAME, m, instance, "out of memory");
  if (hydro_read(m, instance, h)) {
    hydro_free(h);
    return -1;
  }
  d->plugin_data[instance] = (uintptr_t)h;
  return 0;
}

static void hydro_destroy(mjData* d, int instance) {
  hydro_free((Hydro*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static mjtNum dist2(const mjtNum* a, const mjtNum* b) {
  const mjtNum d0 = b[0] - a[0], d1 = b[1] - a[1], d2 = b[2] - a[2];
  return d0 * d0 + d1 * d1 + d2 * d2;
}

/* Pair coefficients (A, B) of the block A I + B r r^T / r^2, as hydro.pair_coefficients, from
 * inv_r = 1 / r. */
static MJSWIM_INLINE void pair(const Hydro* h, int i, int j, mjtNum inv_r, mjtNum* A,
                                mjtNum* B) {
  const mjtNum cr = h->c * inv_r;
  if (h->mobility == MJSWIM_MOBILITY_OSEEN) {
    *A = *B = cr;
  } else if (h->mobility == MJSWIM_MOBILITY_RPY) {
    const mjtNum s = (h->a[i] * h->a[i] + h->a[j] * h->a[j]) * inv_r * inv_r;
    *A = cr * (1.0 + s / 3.0);
    *B = cr * (1.0 - s);
  } else {
    *A = *B = 0.0;
  }
}

/* Lower triangle of the (3n x 3n) mobility of hydro.mobility_3n. */
static void hydro_mobility(const Hydro* h, mjtNum* M) {
  const int n = h->n, n3 = 3 * n;
  for (int i = 0; i < n; i++) {
    const mjtNum self = h->self[i];
    for (int p = 0; p < 3; p++) {
      for (int q = 0; q <= p; q++) M[(3 * i + p) * n3 + 3 * i + q] = p == q ? self : 0.0;
    }
    for (int j = 0; j < i; j++) {
      const mjtNum* xi = h->x + 3 * i;
      const mjtNum* xj = h->x + 3 * j;
      const mjtNum dx[3] = {xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]};
      const mjtNum inv_r = 1.0 / sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]);
      mjtNum A, B;
      pair(h, i, j, inv_r, &A, &B);
      const mjtNum Br2 = B * inv_r * inv_r;
      for (int p = 0; p < 3; p++) {
        for (int q = 0; q < 3; q++) {
          M[(3 * i + p) * n3 + 3 * j + q] = (p == q ? A : 0.0) + Br2 * dx[p] * dx[q];
        }
      }
    }
  }
}

/* sum_k a[k] b[k], k < n; long sums in four interleaved partial sums (independent chains) */
static MJSWIM_INLINE mjtNum dot(const mjtNum* restrict a, const mjtNum* restrict b, int n) {
  mjtNum s0 = 0;
  int k = 0;
  if (n >= 8) {
    mjtNum s1 = 0, s2 = 0, s3 = 0;
    for (; k + 4 <= n; k += 4) {
      s0 += a[k] * b[k];
      s1 += a[k + 1] * b[k + 1];
      s2 += a[k + 2] * b[k + 2];
      s3 += a[k + 3] * b[k + 3];
    }
    s0 = (s0 + s1) + (s2 + s3);
  }
  for (; k < n; k++) s0 += a[k] * b[k];
  return s0;
}

/* In-place Cholesky factorisation of the n x n matrix M in its square-root-free form
 * M = L D L^T (L unit lower triangular, stored below M's diagonal; D's reciprocals in invd; w:
 * room for n).  D's entries are the pivots of the Cholesky factorisation L' L'^T
 * (L' = L D^1/2), so M is positive definite iff every one is > 0.  Returns the first row whose
 * pivot is not > 0 (the pivot in *pivot), or -1.  Reads only M's lower triangle. */
static MJSWIM_INLINE int cholesky(mjtNum* M, int n, mjtNum* invd, mjtNum* w, mjtNum* pivot) {
  for (int r = 0; r < n; r++) {
    mjtNum* Mr = M + r * n;
    for (int c = 0; c < r; c++) w[c] = Mr[c] - dot(w, M + c * n, c);  /* w[c] = (L D)_rc */
    mjtNum dr = Mr[r];
    for (int k = 0; k < r; k++) {
      Mr[k] = w[k] * invd[k];
      dr -= w[k] * Mr[k];
    }
    if (!(dr > 0)) {
      *pivot = dr;
      return r;
    }
    invd[r] = 1.0 / dr;
  }
  return -1;
}

/* y = M^-1 v from the factorisation above (y may be v) */
static MJSWIM_INLINE void cholesky_solve(const mjtNum* L, const mjtNum* invd, int n,
                                         const mjtNum* v, mjtNum* y) {
  for (int r = 0; r < n; r++) y[r] = v[r] - dot(L + r * n, y, r);
  for (int r = n - 1; r >= 0; r--) {
    mjtNum s = y[r] * invd[r];
    for (int k = r + 1; k < n; k++) s -= L[k * n + r] * y[k];
    y[r] = s;
  }
}

/* Spheres on one line moving along it, at positions h->xl along the line with velocities h->vl:
 * in the dof order that groups the components, M is block diagonal, the along-line block Ml
 * (self terms D, pair terms A + B) and two equal across-line blocks Mp (D, A), and v and
 * M^-1 v lie in the along-line block.  Only Ml is factorised: Mp is positive definite whenever
 * Ml is, so M is definite iff Ml is.  For stokes Mp = D; for oseen Mp = (D + Ml) / 2, a mean of
 * two definite matrices, whose smallest eigenvalue is at least half of D's (so no rounding
 * makes it fail where Ml passes); rpy is positive definite for every configuration without
 * overlap (Zuk et al. 2014), which is checked before.  Returns the sphere whose along-line
 * pivot fails (its row of M is 3 i + axis), or -1 with M^-1 v along the line in h->vl. */
static int solve_line(Hydro* h, mjtNum* pivot) {
  const int n = h->n;
  mjtNum* Ml = h->M;
  for (int i = 0; i < n; i++) {
    Ml[i * n + i] = h->self[i];
    for (int j = 0; j < i; j++) {
      mjtNum A, B;
      pair(h, i, j, 1.0 / fabs(h->xl[j] - h->xl[i]), &A, &B);
      Ml[i * n + j] = A + B;
    }
  }
  const int r = cholesky(Ml, n, h->invd, h->w, pivot);
  if (r < 0) cholesky_solve(Ml, h->invd, n, h->vl, h->vl);
  return r;
}

/* (4), (5): the two elements of each muscle node have positive length; else record, return 0 */
static MJSWIM_INLINE int nodes_ok(const Hydro* h, mjData* d, mjtNum* st) {
  for (int k = 0; k < h->nnode; k++) {
    const mjtNum ce = d->qpos[h->node_qpos[k]];
    if (!(ce > 0)) {
      record(st, d, MJSWIM_ERR_CE_LENGTH, k, -1, ce);
      return 0;
    }
    const mjtNum L2 = dist2(d->xpos + 3 * h->node_a[k], d->xpos + 3 * h->node_b[k]);
    if (!(L2 > ce * ce)) {
      record(st, d, MJSWIM_ERR_SERIES_LENGTH, k, -1, sqrt(L2) - ce);
      return 0;
    }
  }
  return 1;
}

/* The step of spheres that each slide along one coordinate axis, the same for all, and lie on
 * one line along it (the paper's swimmer): the general step below reduced to that line, with
 * the Jacobian of sphere i the axis of its slide joint.  Returns 0, doing nothing, if the
 * spheres are not so placed. */
static int hydro_line(const mjModel* m, mjData* d, Hydro* h, mjtNum* st) {
  const int n = h->n;
  const mjtNum* restrict xaxis = d->xaxis;
  const mjtNum* restrict xpos = d->xpos;
  const mjtNum* ax = xaxis + 3 * h->slide[0];
  const int k = ax[1] == 0 && ax[2] == 0 ? 0 : ax[0] == 0 && ax[2] == 0 ? 1
              : ax[0] == 0 && ax[1] == 0 ? 2 : -1;
  if (k < 0) return 0;
  const int p = k == 0 ? 1 : 0, q = k == 2 ? 1 : 2;  /* the other two axes */
  const mjtNum* x0 = xpos + 3 * h->body[0];
  for (int i = 0; i < n; i++) {
    const mjtNum* axi = xaxis + 3 * h->slide[i];
    const mjtNum* xi = xpos + 3 * h->body[i];
    if (axi[p] != 0 || axi[q] != 0 || xi[p] != x0[p] || xi[q] != x0[q]) return 0;
    h->xl[i] = xi[k];
    h->jl[i] = axi[k];
    h->vl[i] = axi[k] * d->qvel[h->chain[h->chainadr[i]]];
  }
  const mjtNum dt = m->opt.timestep;
  for (int i = 0; i < n; i++) {  /* (6) */
    const mjtNum step = fabs(h->vl[i]) * dt;
    if (step > h->a[i]) {
      record(st, d, MJSWIM_ERR_UNSTABLE, i, -1, step);
      return 1;
    }
  }
  for (int i = 0; i < n; i++) {  /* (2) */
    for (int j = i + 1; j < n; j++) {
      const mjtNum r = fabs(h->xl[j] - h->xl[i]);
      if (!(r > h->a[i] + h->a[j])) {
        record(st, d, MJSWIM_ERR_OVERLAP, i, j, r);
        return 1;
      }
    }
  }
  if (!nodes_ok(h, d, st)) return 1;
  mjtNum pivot = 0;
  const int r = solve_line(h, &pivot);  /* (3) */
  if (r >= 0) {
    record(st, d, MJSWIM_ERR_INDEFINITE, r, 3 * r + k, pivot);
    return 1;
  }
  /* f_i = -(M^-1 v)_i + b0_i v_i along the line, into qfrc_passive by J_i^T f_i */
  for (int i = 0; i < n; i++) {
    const mjtNum v = h->jl[i] * d->qvel[h->chain[h->chainadr[i]]];
    d->qfrc_passive[h->chain[h->chainadr[i]]] += h->jl[i] * (h->b0[i] * v - h->vl[i]);
  }
  return 1;
}

static void hydro_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  Hydro* h = (Hydro*)d->plugin_data[instance];
  mjtNum* st = state_of(m, d, instance);
  if (!h || st[MJSWIM_STATE_CODE] != 0) return;
  const int n = h->n, n3 = 3 * n, nq = m->nq, nv = m->nv;
  const mjtNum* restrict qpos = d->qpos;
  const mjtNum* restrict qvel = d->qvel;
  const mjtNum* restrict xpos = d->xpos;
  const mjtNum* restrict a = h->a;
  mjtNum* restrict x = h->x;
  mjtNum* restrict v = h->v;
  mjtNum* restrict jac = h->jac;

  /* (1) a non-finite state: x * 0 is 0 for finite x and NaN otherwise, so one sum tells */
  mjtNum probe = 0;
  for (int k = 0; k < nq; k++) probe += qpos[k] * 0.0;
  for (int k = 0; k < nv; k++) probe += qvel[k] * 0.0;
  if (probe != 0) {
    for (int k = 0; k < nq; k++) {
      if (!isfinite(qpos[k])) { record(st, d, MJSWIM_ERR_NONFINITE, k, 0, qpos[k]); return; }
    }
    for (int k = 0; k < nv; k++) {
      if (!isfinite(qvel[k])) { record(st, d, MJSWIM_ERR_NONFINITE, k, 1, qvel[k]); return; }
    }
  }

  if (h->all_slide && hydro_line(m, d, h, st)) return;

  /* positions of the sphere centres, the nonzero columns of their translational Jacobians
   * (as mj_jacBody: cdof's linear part plus its angular part cross the offset from the
   * subtree's centre of mass), and their velocities J qvel.
   * (6) a sphere that moves more than its radius in one step is a numerical instability, not
   * physics (swimming speeds are far below a / dt): reported before it shows as an overlap.
   * Squared lengths throughout: no square root unless a check fails. */
  const mjtNum dt2 = m->opt.timestep * m->opt.timestep;
  int on_axis[3] = {1, 1, 1};  /* every centre on the line through sphere 0 along x, y, z */
  for (int i = 0; i < n; i++) {
    const int body = h->body[i];
    const mjtNum* com = d->subtree_com + 3 * m->body_rootid[body];
    mjtNum* xi = x + 3 * i;
    mjtNum* vi = v + 3 * i;
    xi[0] = xpos[3 * body];
    xi[1] = xpos[3 * body + 1];
    xi[2] = xpos[3 * body + 2];
    const mjtNum o0 = xi[0] - com[0], o1 = xi[1] - com[1], o2 = xi[2] - com[2];
    mjtNum v0 = 0, v1 = 0, v2 = 0;
    for (int c = h->chainadr[i]; c < h->chainadr[i + 1]; c++) {
      const int dof = h->chain[c];
      const mjtNum* cdof = d->cdof + 6 * dof;
      const mjtNum qv = qvel[dof];
      mjtNum* J = jac + 3 * c;
      J[0] = cdof[3] + (cdof[1] * o2 - cdof[2] * o1);
      J[1] = cdof[4] + (cdof[2] * o0 - cdof[0] * o2);
      J[2] = cdof[5] + (cdof[0] * o1 - cdof[1] * o0);
      v0 += J[0] * qv;
      v1 += J[1] * qv;
      v2 += J[2] * qv;
    }
    vi[0] = v0;
    vi[1] = v1;
    vi[2] = v2;
    const mjtNum step2 = (v0 * v0 + v1 * v1 + v2 * v2) * dt2;
    if (step2 > a[i] * a[i]) {
      record(st, d, MJSWIM_ERR_UNSTABLE, i, -1, sqrt(step2));
      return;
    }
    const int same0 = (xi[0] == x[0]) & (v0 == 0), same1 = (xi[1] == x[1]) & (v1 == 0);
    const int same2 = (xi[2] == x[2]) & (v2 == 0);
    on_axis[0] &= same1 & same2;
    on_axis[1] &= same0 & same2;
    on_axis[2] &= same0 & same1;
  }

  /* (2) overlap */
  for (int i = 0; i < n; i++) {
    for (int j = i + 1; j < n; j++) {
      const mjtNum r2 = dist2(x + 3 * i, x + 3 * j), s = a[i] + a[j];
      if (!(r2 > s * s)) { record(st, d, MJSWIM_ERR_OVERLAP, i, j, sqrt(r2)); return; }
    }
  }

  /* (4), (5) */
  if (!nodes_ok(h, d, st)) return;

  /* (3) definiteness, by the Cholesky factorisation that gives the force */
  mjtNum* restrict qfrc = d->qfrc_passive;
  mjtNum pivot = 0;
  const int axis = on_axis[0] ? 0 : on_axis[1] ? 1 : on_axis[2] ? 2 : -1;
  if (axis >= 0) {  /* on a coordinate axis, moving along it: f is along the line */
    for (int i = 0; i < n; i++) {
      h->xl[i] = x[3 * i + axis];
      h->vl[i] = v[3 * i + axis];
    }
    const int r = solve_line(h, &pivot);
    if (r >= 0) { record(st, d, MJSWIM_ERR_INDEFINITE, r, 3 * r + axis, pivot); return; }
    for (int i = 0; i < n; i++) {
      const mjtNum f = h->b0[i] * v[3 * i + axis] - h->vl[i];
      for (int c = h->chainadr[i]; c < h->chainadr[i + 1]; c++) {
        qfrc[h->chain[c]] += jac[3 * c + axis] * f;
      }
    }
    return;
  }
  hydro_mobility(h, h->M);
  const int row = cholesky(h->M, n3, h->invd, h->w, &pivot);
  if (row >= 0) { record(st, d, MJSWIM_ERR_INDEFINITE, row / 3, row, pivot); return; }
  cholesky_solve(h->M, h->invd, n3, v, h->y);

  /* f_i = -(M^-1 v)_i + b0_i v_i, into qfrc_passive by J_i^T f_i */
  const mjtNum* restrict y = h->y;
  for (int i = 0; i < n; i++) {
    const mjtNum b0 = h->b0[i];
    const mjtNum f0 = b0 * v[3 * i] - y[3 * i];
    const mjtNum f1 = b0 * v[3 * i + 1] - y[3 * i + 1];
    const mjtNum f2 = b0 * v[3 * i + 2] - y[3 * i + 2];
    for (int c = h->chainadr[i]; c < h->chainadr[i + 1]; c++) {
      const mjtNum* J = jac + 3 * c;
      qfrc[h->chain[c]] += J[0] * f0 + J[1] * f1 + J[2] * f2;
    }
  }
}

static int hydro_nstate(const mjModel* m, int instance) {
  (void)m;
  (void)instance;
  return MJSWIM_HYDRO_NSTATE;
}

/*---------------------------------- mjswim.signal --------------------------------------------*/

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

/*---------------------------------- mjswim.hill ----------------------------------------------*/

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

/*---------------------------------- registration ---------------------------------------------*/

mjPLUGIN_LIB_INIT(mjswim) {
  /* an mjpPlugin built for other headers would be read with the wrong layout: register nothing */
  if (abi_mismatch()) {
    mju_warning("mjswim plugins: compiled against MuJoCo headers %d but running with MuJoCo "
                "library %d; not registered (rebuild them for this MuJoCo)",
                mjVERSION_HEADER, mj_version());
    return;
  }
  static const char* hydro_attributes[] = {MJSWIM_HYDRO_ATTRIBUTES};
  static const char* signal_attributes[] = {MJSWIM_SIGNAL_ATTRIBUTES};
  static const char* hill_attributes[] = {MJSWIM_HILL_ATTRIBUTES};
  mjpPlugin p;

  mjp_defaultPlugin(&p);
  p.name = MJSWIM_HYDRO_NAME;
  p.capabilityflags |= mjPLUGIN_PASSIVE;
  p.nattribute = MJSWIM_HYDRO_NATTRIBUTE;
  p.attributes = hydro_attributes;
  p.nstate = hydro_nstate;
  p.init = hydro_init;
  p.destroy = hydro_destroy;
  p.reset = reset_state;
  p.compute = hydro_compute;
  mjp_registerPlugin(&p);

  mjp_defaultPlugin(&p);
  p.name = MJSWIM_SIGNAL_NAME;
  p.capabilityflags |= mjPLUGIN_ACTUATOR;
  p.nattribute = MJSWIM_SIGNAL_NATTRIBUTE;
  p.attributes = signal_attributes;
  p.nstate = signal_nstate;
  p.init = signal_init;
  p.destroy = signal_destroy;
  p.reset = reset_state;
  p.compute = signal_compute;
  mjp_registerPlugin(&p);

  mjp_defaultPlugin(&p);
  p.name = MJSWIM_HILL_NAME;
  p.capabilityflags |= mjPLUGIN_ACTUATOR;
  p.nattribute = MJSWIM_HILL_NATTRIBUTE;
  p.attributes = hill_attributes;
  p.nstate = hill_nstate;
  p.init = hill_init;
  p.destroy = hill_destroy;
  p.reset = reset_state;
  p.compute = hill_compute;
  p.actuator_act_dot = hill_act_dot;
  mjp_registerPlugin(&p);
}
