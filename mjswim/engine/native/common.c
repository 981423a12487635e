/*
 * What every mjswim plugin uses (declared in common.h): the report of a failed init, the ABI
 * check, config parsing, Fourier series, the plugin-state reset, the actuator and body helpers,
 * and the functions the library exports for mjswim/engine/library.py to read (ctypes).
 */
#include "common.h"

#include <ctype.h>
#include <stdarg.h>
#include <stdio.h>

/*---------------------------------- init errors ----------------------------------------------*/

/* Why the last init in this thread failed: MuJoCo only reports "plugin->init failed for plugin
 * id k", so the reason is also kept here for mjswim.engine.library.make_data to raise. */
static MJSWIM_THREAD char init_error[1024];

MJSWIM_EXPORT const char* mjswim_init_error(void) { return init_error; }
MJSWIM_EXPORT void mjswim_clear_init_error(void) { init_error[0] = '\0'; }
MJSWIM_EXPORT int mjswim_header_version(void) { return mjVERSION_HEADER; }
MJSWIM_EXPORT const char* mjswim_layout_digest(void) { return MJSWIM_LAYOUT_DIGEST; }

MJSWIM_EXPORT int mjswim_plugin_slot(const char* name) {
  int slot = -1;
  return mjp_getPlugin(name, &slot) ? slot : -1;
}

const char* instance_name(const mjModel* m, int instance) {
  const char* name = mj_id2name(m, mjOBJ_PLUGIN, instance);
  return name && name[0] ? name : "(unnamed)";
}

/* Record why init failed (also as a MuJoCo warning); -1 for init to return. */
int fail(const char* plugin, const mjModel* m, int instance, const char* fmt, ...) {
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
int abi_mismatch(void) { return mj_version() != mjVERSION_HEADER; }

int check_abi(const char* plugin, const mjModel* m, int instance) {
  if (abi_mismatch()) {
    return fail(plugin, m, instance, "compiled against MuJoCo headers %d but running with MuJoCo "
                "library %d (%s); rebuild the plugin (mjswim.engine.plugin.build) for this MuJoCo",
                mjVERSION_HEADER, mj_version(), mj_versionString());
  }
  return 0;
}

/*---------------------------------- config parsing -------------------------------------------*/

/* Count the whitespace-separated tokens of s. */
int count_tokens(const char* s) {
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
int next_token(const char** s, char* buf, int bufsize) {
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
int parse_numbers(const char* s, mjtNum* out, int max) {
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

const char* config(const mjModel* m, int instance, const char* attribute) {
  const char* value = mj_getPluginConfig(m, instance, attribute);
  return value ? value : "";
}

static int is_blank(const char* s) { return count_tokens(s) == 0; }

/* One number: the attribute's value, or dflt if absent (required: dflt = NAN). */
int read_scalar(const char* plugin, const mjModel* m, int instance, const char* attribute,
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
int read_per_sphere(const char* plugin, const mjModel* m, int instance,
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

/* c0 from attribute c0_attr (default 0), omega (default 1), harmonics "j a_j b_j ...". */
int read_fourier(const char* plugin, const mjModel* m, int instance, const char* c0_attr,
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

void free_fourier(Fourier* f) {
  free(f->j);
  free(f->a);
  free(f->b);
}

mjtNum fourier(const Fourier* f, mjtNum t) {
  mjtNum u = f->c0;
  for (int k = 0; k < f->n; k++) {
    const mjtNum phase = f->j[k] * f->omega * t;
    u += f->a[k] * sin(phase) + f->b[k] * cos(phase);
  }
  return u;
}

/*---------------------------------- plugin state ---------------------------------------------*/

void reset_state(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)plugin_data;
  mju_zero(plugin_state, m->plugin_statenum[instance]);
}

/*---------------------------------- actuators ------------------------------------------------*/

/* The actuators driven by instance (count; ids into *ids, malloc'ed). */
int plugin_actuators(const mjModel* m, int instance, int** ids) {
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
int check_actuators(const char* plugin, const mjModel* m, int instance, const int* ids,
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


/*---------------------------------- bodies ---------------------------------------------------*/

int movable_body(const mjModel* m, const char* name) {
  const int id = mj_name2id(m, mjOBJ_BODY, name);
  return id > 0 ? id : -1;  /* the world body cannot move */
}

int body_chain(const mjModel* m, int body, int* out) {
  const int weld = m->body_weldid[body];
  int n = 0;
  if (m->body_dofnum[weld] == 0) return 0;
  for (int i = m->body_dofadr[weld] + m->body_dofnum[weld] - 1; i >= 0; i = m->dof_parentid[i]) {
    if (out) out[n] = i;
    n++;
  }
  return n;
}

int read_bodies(const char* plugin, const mjModel* m, int instance, const char* bodies, int n,
                int* body, int* chainadr, int** chain, mjtNum** jac) {
  char name[512];
  const char* s = bodies;
  chainadr[0] = 0;
  for (int i = 0; i < n; i++) {
    if (next_token(&s, name, sizeof(name)) <= 0 || (body[i] = movable_body(m, name)) < 0) {
      return fail(plugin, m, instance, "attribute 'bodies': no movable body named '%s'", name);
    }
    for (int k = 0; k < i; k++) {
      if (body[k] == body[i]) {
        return fail(plugin, m, instance, "attribute 'bodies': body '%s' is given twice", name);
      }
    }
    chainadr[i + 1] = chainadr[i] + body_chain(m, body[i], NULL);
  }
  const int nchain = chainadr[n];
  *chain = (int*)malloc(sizeof(int) * (nchain ? nchain : 1));
  *jac = (mjtNum*)malloc(sizeof(mjtNum) * 3 * (nchain ? nchain : 1));
  if (!*chain || !*jac) return fail(plugin, m, instance, "out of memory for %d spheres", n);
  for (int i = 0; i < n; i++) body_chain(m, body[i], *chain + chainadr[i]);
  return 0;
}

void chain_jacobian(const mjModel* m, const mjData* d, int body, const int* chain, int nchain,
                    mjtNum* J) {
  const mjtNum* x = d->xpos + 3 * body;
  const mjtNum* com = d->subtree_com + 3 * m->body_rootid[body];
  const mjtNum o0 = x[0] - com[0], o1 = x[1] - com[1], o2 = x[2] - com[2];
  for (int c = 0; c < nchain; c++) {
    const mjtNum* cdof = d->cdof + 6 * chain[c];
    mjtNum* Jc = J + 3 * c;
    Jc[0] = cdof[3] + (cdof[1] * o2 - cdof[2] * o1);
    Jc[1] = cdof[4] + (cdof[2] * o0 - cdof[0] * o2);
    Jc[2] = cdof[5] + (cdof[0] * o1 - cdof[1] * o0);
  }
}
