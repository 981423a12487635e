/*
 * mjswim_run: a whole run of mj_step in one C call, with the checks mjswim.engine.runner makes
 * after every chunk (the plugins' error records, MuJoCo's bad-state warnings, a finite time) and
 * a state row recorded at every sample.  The Python loop pays for its hooks (~13 % of a run) and
 * holds the GIL while it runs them; this loop holds nothing (ctypes releases the GIL around the
 * call), so runs of different mjData in different threads proceed in parallel.
 *
 * A MuJoCo error (mju_error) inside the run returns to the caller with -1 and its message in
 * mjswim_run_error(), as MuJoCo's Python bindings turn it into an exception: the loop installs
 * its own thread-local log handler for the call, the mechanism those bindings use.
 */
#include "common.h"

#include <setjmp.h>
#include <stdio.h>

/* MuJoCo's thread-local log handler (libmujoco exports it for its Python bindings; no public
 * header declares it).  Weak (with GCC and Clang), so that a libmujoco without it still loads the
 * library: the run then leaves errors to the global handler, which ends the process. */
extern mjfLogHandler _mjPRIVATE_setTlsLogHandler(mjfLogHandler handler) MJSWIM_WEAK;
extern mjfLogHandler _mjPRIVATE_getGlobalLogHandler(void) MJSWIM_WEAK;

static MJSWIM_THREAD jmp_buf run_escape;
static MJSWIM_THREAD char run_error[1024];
static MJSWIM_THREAD mjfLogHandler run_forward;   /* where warnings go meanwhile */
static MJSWIM_THREAD mjfLogHandler run_previous;  /* the handler to restore after the run */

/* The message of the MuJoCo error that ended the last mjswim_run in this thread ("" if none). */
MJSWIM_EXPORT const char* mjswim_run_error(void) { return run_error; }

/* 1 if m and d are the mjModel and mjData whose body_pos and xpos buffers are the given ones
 * (what the Python bindings' arrays of the same objects point at). */
MJSWIM_EXPORT int mjswim_is_model_and_data(const mjModel* m, const mjData* d,
                                           const mjtNum* body_pos, const mjtNum* xpos) {
  return m && d && m->body_pos == body_pos && d->xpos == xpos;
}

static void run_log(const mjLogMessage* msg) {
  if (msg->level != mjLOG_ERROR) {
    if (run_forward) run_forward(msg);
    return;
  }
  snprintf(run_error, sizeof(run_error), "%.200s%s%.800s", msg->func ? msg->func : "",
           msg->func ? ": " : "", msg->subject);
  longjmp(run_escape, 1);
}

static const int bad_warnings[] = {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC};
#define NBAD ((int)(sizeof(bad_warnings) / sizeof(bad_warnings[0])))

/* 1 if the run must stop here: an error record is set, a bad-state warning counted since the
 * start, or the time is not finite. */
static int stopped(const mjData* d, const int* error_adr, int nerror, const int* warned) {
  for (int e = 0; e < nerror; e++) {
    if (d->plugin_state[error_adr[e]] != 0) return 1;
  }
  for (int w = 0; w < NBAD; w++) {
    if (d->warning[bad_warnings[w]].number != warned[w]) return 1;
  }
  return !isfinite(d->time);
}

/* Step d through nchunk chunks of chunk[k] calls to mj_step.
 *
 * Row 0 of state_out (mj_stateSize(m, spec) wide) is mj_getState(m, d, spec) at the start, row
 * k + 1 the state after chunk k; sensor_out (nsensordata wide, may be NULL) the same rows of
 * d->sensordata.  After the start and after every chunk the run stops if a plugin's error record
 * is set (d->plugin_state[error_adr[e]] != 0, its first field the error code), if
 * mjWARN_BADQPOS, mjWARN_BADQVEL or mjWARN_BADQACC counted up since the start, or if the time is
 * not finite; the record and d are left as they are.
 *
 * Returns the number of chunks completed: nchunk if every check passed; k < nchunk if chunk k
 * (or, for k = 0 with d->time unchanged, the start) failed them, its state then in row k + 1.
 * -1 on a MuJoCo error, its message in mjswim_run_error() (d is then as the error left it: reset
 * it before use). */
MJSWIM_EXPORT int mjswim_run(const mjModel* m, mjData* d, int nchunk, const int* chunk,
                             unsigned int spec, mjtNum* state_out, mjtNum* sensor_out,
                             const int* error_adr, int nerror) {
  const int intercept = _mjPRIVATE_setTlsLogHandler != NULL;
  run_error[0] = '\0';
  if (intercept) {
    run_previous = _mjPRIVATE_setTlsLogHandler(run_log);
    run_forward = run_previous ? run_previous
                : _mjPRIVATE_getGlobalLogHandler ? _mjPRIVATE_getGlobalLogHandler() : NULL;
    if (setjmp(run_escape)) {
      _mjPRIVATE_setTlsLogHandler(run_previous);
      return -1;
    }
  }
  const int nstate = mj_stateSize(m, spec), nsensor = m->nsensordata;
  int warned[NBAD];
  for (int w = 0; w < NBAD; w++) warned[w] = d->warning[bad_warnings[w]].number;
  int done = nchunk;  /* only written after the last call that can reach run_log's longjmp */
  mj_getState(m, d, state_out, spec);
  if (sensor_out) mju_copy(sensor_out, d->sensordata, nsensor);
  if (stopped(d, error_adr, nerror, warned)) {
    done = 0;
  } else {
    for (int k = 0; k < nchunk; k++) {
      for (int s = 0; s < chunk[k]; s++) mj_step(m, d);
      mj_getState(m, d, state_out + (size_t)(k + 1) * nstate, spec);
      if (sensor_out) mju_copy(sensor_out + (size_t)(k + 1) * nsensor, d->sensordata, nsensor);
      if (stopped(d, error_adr, nerror, warned)) {
        done = k;
        break;
      }
    }
  }
  if (intercept) _mjPRIVATE_setTlsLogHandler(run_previous);
  return done;
}
