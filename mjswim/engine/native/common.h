/*
 * What every mjswim plugin uses (C99; common.c): the report of a failed init, the ABI check,
 * config parsing, Fourier series, the plugin-state error record, the actuator and body helpers;
 * and the registration function of each plugin (hydro.c, signal.c, hill.c, bend.c), which
 * mjswim_plugin.c calls.
 *
 * Names, config attributes, the plugin-state layout, the error codes and the mobility codes come
 * from mjswim_layout.h, generated from the table in mjswim/engine/layout.py.
 */
#ifndef MJSWIM_COMMON_H_
#define MJSWIM_COMMON_H_

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "mjswim_layout.h"

#if defined(__GNUC__) || defined(__clang__)
#define MJSWIM_EXPORT __attribute__((visibility("default")))
#define MJSWIM_THREAD __thread
#define MJSWIM_INLINE __attribute__((always_inline)) inline
#define MJSWIM_PRINTF(f, a) __attribute__((format(printf, f, a)))
#define MJSWIM_WEAK __attribute__((weak))
#else
#define MJSWIM_EXPORT
#define MJSWIM_THREAD
#define MJSWIM_INLINE inline
#define MJSWIM_PRINTF(f, a)
#define MJSWIM_WEAK
#endif

/*---------------------------------- init errors ----------------------------------------------*/

/* Forget the reason of the last failed init in this thread (each init starts with it). */
MJSWIM_EXPORT void mjswim_clear_init_error(void);

/* The instance's name, or "(unnamed)". */
const char* instance_name(const mjModel* m, int instance);

/* Record why init failed (also as a MuJoCo warning); -1 for init to return. */
int fail(const char* plugin, const mjModel* m, int instance, const char* fmt, ...)
    MJSWIM_PRINTF(4, 5);

/* The library must run against the MuJoCo it was compiled for: mjModel, mjData and mjpPlugin
 * change layout between versions. */
int abi_mismatch(void);
int check_abi(const char* plugin, const mjModel* m, int instance);

/*---------------------------------- config parsing -------------------------------------------*/

/* Count the whitespace-separated tokens of s. */
int count_tokens(const char* s);

/* Copy the next token of *s into buf (size bufsize, truncated if longer) and advance *s past
 * it: 1, or 0 if there is none, or -1 if it was too long. */
int next_token(const char** s, char* buf, int bufsize);

/* Parse every token of s as a finite number into out (room for max); the count, or -1 on a
 * token that is not a finite number, or -2 if there are more than max. */
int parse_numbers(const char* s, mjtNum* out, int max);

/* The attribute's value, "" if absent. */
const char* config(const mjModel* m, int instance, const char* attribute);

/* One number: the attribute's value, or dflt if absent (required: dflt = NAN). */
int read_scalar(const char* plugin, const mjModel* m, int instance, const char* attribute,
                mjtNum dflt, mjtNum* out);

/* One number or n numbers (a scalar is broadcast), each >= lower (> lower if strict). */
int read_per_sphere(const char* plugin, const mjModel* m, int instance, const char* attribute,
                    int n, mjtNum dflt, mjtNum lower, int strict, mjtNum* out);

/*---------------------------------- Fourier series -------------------------------------------*/

typedef struct {
  mjtNum c0, omega;
  int n;
  int* j;
  mjtNum *a, *b;
} Fourier;

/* c0 from attribute c0_attr (default 0), omega (default 1), harmonics "j a_j b_j ...". */
int read_fourier(const char* plugin, const mjModel* m, int instance, const char* c0_attr,
                 const char* omega_attr, const char* harmonics_attr, Fourier* f);
void free_fourier(Fourier* f);

/* c0 + sum_j a_j sin(j omega t) + b_j cos(j omega t) */
mjtNum fourier(const Fourier* f, mjtNum t);

/*---------------------------------- plugin state ---------------------------------------------*/

/* The instance's plugin state: the error record [code, time, i, j, value] first (a plugin may
 * keep more after it). */
static MJSWIM_INLINE mjtNum* state_of(const mjModel* m, mjData* d, int instance) {
  return d->plugin_state + m->plugin_stateadr[instance];
}

/* The reset callback of every plugin: the state zeroed (no error). */
void reset_state(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance);

/* Keep the first error only. */
static MJSWIM_INLINE void record(mjtNum* st, const mjData* d, int code, int i, int j,
                                 mjtNum value) {
  if (st[MJSWIM_STATE_CODE] != 0) return;
  st[MJSWIM_STATE_CODE] = code;
  st[MJSWIM_STATE_TIME] = d->time;
  st[MJSWIM_STATE_I] = i;
  st[MJSWIM_STATE_J] = j;
  st[MJSWIM_STATE_VALUE] = value;
}

/*---------------------------------- actuators ------------------------------------------------*/

/* The actuators driven by instance (count; ids into *ids, malloc'ed), -1 if out of memory. */
int plugin_actuators(const mjModel* m, int instance, int** ids);

/* Every actuator of the instance has one force output and actnum activations. */
int check_actuators(const char* plugin, const mjModel* m, int instance, const int* ids, int n,
                    int actnum);

/*---------------------------------- bodies ---------------------------------------------------*/

/* The world body cannot move: the id of the body named name, or -1 if there is none or it is
 * the world. */
int movable_body(const mjModel* m, const char* name);

/* The dofs whose columns of the body's translational Jacobian can be nonzero, in the order
 * mj_jac visits them (the ancestor chain of the body's last dof), into out (if not NULL); their
 * count. */
int body_chain(const mjModel* m, int body, int* out);

/* The translational Jacobian of the body's frame origin, columns of the dofs chain[0..nchain-1]
 * (body_chain) into J (3 x nchain, column c at J + 3c), as mj_jacBody: cdof's linear part plus
 * its angular part cross the offset from the subtree's centre of mass. */
void chain_jacobian(const mjModel* m, const mjData* d, int body, const int* chain, int nchain,
                    mjtNum* J);

/* The n bodies named in the list ``bodies`` (each movable, none twice) into body[n], the start
 * of each one's dof chain (body_chain) in chainadr[n + 1], the chains one after another into a
 * new *chain and a new 3 x (their length) Jacobian buffer *jac (freed by the caller); 0, or -1
 * after fail(plugin, ...) naming the bad body or the memory. */
int read_bodies(const char* plugin, const mjModel* m, int instance, const char* bodies, int n,
                int* body, int* chainadr, int** chain, mjtNum** jac);

/*---------------------------------- the plugins ----------------------------------------------*/

void register_hydro(void);   /* hydro.c: mjswim.hydro */
void register_signal(void);  /* signal.c: mjswim.signal */
void register_hill(void);    /* hill.c: mjswim.hill */
void register_bend(void);    /* bend.c: mjswim.bend */

#endif  /* MJSWIM_COMMON_H_ */
