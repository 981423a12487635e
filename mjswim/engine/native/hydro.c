/*
 * mjswim.hydro (passive force): the hydrodynamic force on N spheres in 3D, exactly
 * mjswim.hydro.drag_forces: the 3x3-block mobility M (Oseen, RPY for unequal radii, or Stokes in
 * free space; above a plane no-slip wall at z = 0, Swan & Brady's RPY or Blake's point forces)
 * of the sphere centres, f = -(M^-1 v), plus b0_i v_i (the part of the isolated drag the model
 * carries as implicit joint damping), entered into qfrc_passive through each body's
 * translational Jacobian at its frame origin.
 *
 * The solve (plugin.SOLVERS): spheres on one line moving along it in free space, an N x N
 * system factorised every step; stokes, M diagonal, a division; otherwise M factorised every
 * step (its pivots the definiteness check), or, at N >= MJSWIM_CG_MIN_SPHERES, conjugate
 * gradients preconditioned by the factor of M at a reference configuration kept in the plugin
 * state, (3N)^2 per iteration instead of (3N)^3 / 6 per step; for oseen and oseen-wall every
 * step that iterates carries a certificate that M is positive definite (plugin.CG_CERTIFIED).
 *
 * The free-space models enter through the coefficients of the block A I + B r r^T / r^2 of a
 * pair of spheres (hydro.pair_coefficients): pair(), which the collinear solve uses, and the
 * same formulas written out per model in the loops of hydro_mobility(), which assembles M (so
 * that they vectorise).  The wall models add the wall's images to those blocks and a
 * height-dependent self block (hydro_mobility_wall); they leave the collinear reductions
 * (solve_line, which needs M's along-line block to decouple, and hydro_line) to the free-space
 * models: a line parallel to a wall does not stay a line.  The 3D solvers take any M.  The
 * kernels of the cg solve work four rows at a time on pairs of doubles (pair_t).
 *
 * The config is parsed at init into data owned by that mjData (d->plugin_data), together with
 * the work buffers; the step writes only into its own mjData.  The first error is recorded in
 * the instance's plugin state [code, time, i, j, value] (common.h), which reset zeroes and
 * mj_getState / mujoco.rollout carry with the rest of the state; after it the instance adds no
 * force.
 */
#include "common.h"

#include <float.h>

typedef struct {
  int n;              /* spheres */
  int mobility;       /* MJSWIM_MOBILITY_* */
  int free;           /* the free-space model of its pair blocks (rpy for rpy-wall, ...) */
  int wall;           /* above the plane wall z = 0 */
  int cg;             /* solve by conjugate gradients (the state holds HYDRO_CG_FIELDS, x_ref) */
  int certify;        /* cg iterates only on a certificate of definiteness (plugin.CG_CERTIFIED) */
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
  mjtNum* w;          /* (3n) Cholesky work row; the mobility's pair coefficients */
  mjtNum* xs;         /* (3n) the centres by coordinate, x0[n] x1[n] x2[n], for the assembly */
  /* wall only */
  mjtNum* fax;        /* (n) a_i^2 / 6, Faxen's coefficients */
  mjtNum* co;         /* (7n) the pair coefficients of one row of spheres */
  /* cg only */
  float* L;           /* the unit lower factor L of P = L D L^T, M at the reference configuration,
                       * rows packed below the diagonal (3n (3n - 1) / 2), in single precision:
                       * a preconditioner needs no more, and the solves read half the bytes */
  mjtNum* Pinvd;      /* (3n) D^-1, reciprocals of P's pivots */
  mjtNum* key;        /* (3n) the reference configuration P was factorised at */
  int have_key;       /* P and key hold a factor (a cache: the state's x_ref says which) */
  mjtNum *r, *z, *p, *q;  /* (3n) cg vectors */
  /* certify only (with the cache P, key) */
  float* Mref;        /* M at the reference, lower triangle packed by rows (3n (3n + 1) / 2),
                       * rounded to single precision (the certificate allows for it: rho) */
  mjtNum rho;         /* max_r sum_c |Mref_rc| sc_r sc_c, in double */
  mjtNum sigma;       /* lambda_min(D^-1/2 Mref D^-1/2) > sigma, proved by the pivots of Mref -
                       * sigma D (0: no certificate) */
  mjtNum* sc;         /* (3n) D^-1/2: 1 / sqrt(self_i) */
} Hydro;

static void hydro_free(Hydro* h) {
  if (!h) return;
  void* buffers[] = {h->body, h->a, h->b0, h->self, h->chainadr, h->chain, h->slide,
                     h->node_qpos, h->node_a, h->node_b, h->x, h->v, h->y, h->xs, h->jac, h->M,
                     h->xl, h->vl, h->jl, h->invd, h->w, h->fax, h->co, h->L, h->Pinvd, h->key,
                     h->r, h->z, h->p, h->q, h->Mref, h->sc};
  for (size_t k = 0; k < sizeof(buffers) / sizeof(buffers[0]); k++) free(buffers[k]);
  free(h);
}

/* The mobility model named by the attribute, -1 if none is. */
static int mobility_code(const char* name) {
  const char* names[] = {MJSWIM_MOBILITY_NAMES};
  for (int k = 0; k < MJSWIM_NMOBILITY; k++) {
    if (strcmp(name, names[k]) == 0) return k;
  }
  return -1;
}

/* The free-space model whose pair blocks a wall model adds its images to. */
static int free_part(int mobility) {
  return mobility == MJSWIM_MOBILITY_RPY_WALL ? MJSWIM_MOBILITY_RPY
         : mobility == MJSWIM_MOBILITY_OSEEN_WALL ? MJSWIM_MOBILITY_OSEEN : mobility;
}

/* The models cg solves: positive definite wherever the checks pass (plugin.CG_DEFINITE), or
 * with a certificate at every step that iterates (plugin.CG_CERTIFIED).  Not stokes: it
 * divides. */
static int cg_solves(int mobility) {
  return MJSWIM_CG_DEFINITE(mobility) || MJSWIM_CG_CERTIFIED(mobility);
}

/* The solver named by the attribute ("" : auto), -1 if none is. */
static int solver_code(const char* name) {
  const char* names[] = {MJSWIM_SOLVER_NAMES};
  if (!name[0]) return MJSWIM_SOLVER_AUTO;
  for (int k = 0; k < MJSWIM_NSOLVER; k++) {
    if (strcmp(name, names[k]) == 0) return k;
  }
  return -1;
}

/* 1 if the instance solves by cg (its state then holds HYDRO_CG_FIELDS and x_ref): read from
 * the config alone, for nstate, which MuJoCo asks before init. */
static int uses_cg(const mjModel* m, int instance, int n) {
  const char* attrs[] = {MJSWIM_HYDRO_ATTRIBUTES};
  const int mobility = mobility_code(config(m, instance, attrs[MJSWIM_HYDRO_MOBILITY]));
  char solver[64];
  const char* s = config(m, instance, attrs[MJSWIM_HYDRO_SOLVER]);
  if (next_token(&s, solver, sizeof(solver)) < 0) return 0;
  const int code = solver_code(solver);
  if (mobility < 0 || !cg_solves(mobility)) return 0;
  return code == MJSWIM_SOLVER_CG || (code == MJSWIM_SOLVER_AUTO && n >= MJSWIM_CG_MIN_SPHERES);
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
  mjtNum** nums3[] = {&h->x, &h->v, &h->y, &h->invd, &h->w, &h->xs};
  for (size_t k = 0; k < sizeof(nums3) / sizeof(nums3[0]); k++) {
    *nums3[k] = (mjtNum*)malloc(sizeof(mjtNum) * n3);
  }
  h->M = (mjtNum*)malloc(sizeof(mjtNum) * n3 * n3);
  h->body = (int*)malloc(sizeof(int) * n);
  h->slide = (int*)malloc(sizeof(int) * n);
  h->chainadr = (int*)malloc(sizeof(int) * (n + 1));
  if (!h->a || !h->b0 || !h->self || !h->xl || !h->vl || !h->jl || !h->x || !h->v || !h->y ||
      !h->invd || !h->w || !h->xs || !h->M || !h->body || !h->slide || !h->chainadr) {
    return fail(P, m, instance, "out of memory for %d spheres", n);
  }
  if (read_bodies(P, m, instance, bodies, n, h->body, h->chainadr, &h->chain, &h->jac)) return -1;
  h->all_slide = 1;
  for (int i = 0; i < n; i++) {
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

  /* mobility, solver */
  const char* mob = config(m, instance, attrs[MJSWIM_HYDRO_MOBILITY]);
  h->mobility = mobility_code(mob);
  if (h->mobility < 0) {
    const char* names[] = {MJSWIM_MOBILITY_NAMES};
    char choices[256] = "";
    for (int k = 0; k < MJSWIM_NMOBILITY; k++) {
      strncat(choices, k ? (k + 1 < MJSWIM_NMOBILITY ? ", " : " or ") : "",
              sizeof(choices) - strlen(choices) - 1);
      strncat(choices, names[k], sizeof(choices) - strlen(choices) - 1);
    }
    return fail(P, m, instance, "attribute 'mobility'=\"%s\": choose %s", mob, choices);
  }
  h->free = free_part(h->mobility);
  h->wall = MJSWIM_IS_WALL(h->mobility);
  if (h->wall) {
    h->fax = (mjtNum*)malloc(sizeof(mjtNum) * n);
    h->co = (mjtNum*)malloc(sizeof(mjtNum) * 7 * n);
    if (!h->fax || !h->co) return fail(P, m, instance, "out of memory for %d spheres", n);
    for (int i = 0; i < n; i++) h->fax[i] = h->a[i] * h->a[i] / 6.0;
  }
  const char* solver = config(m, instance, attrs[MJSWIM_HYDRO_SOLVER]);
  char token[64];
  const char* rest = solver;
  const int code = next_token(&rest, token, sizeof(token)) < 0 || count_tokens(solver) > 1
                   ? -1 : solver_code(token);
  if (code < 0) {
    return fail(P, m, instance, "attribute 'solver'=\"%s\": choose auto, cholesky or cg",
                solver);
  }
  if (code == MJSWIM_SOLVER_CG && !cg_solves(h->mobility)) {
    return fail(P, m, instance, "attribute 'solver'=\"cg\": the %s mobility is diagonal and is "
                "solved by a division; use solver=\"auto\"", mob);
  }
  h->cg = uses_cg(m, instance, n);
  h->certify = h->cg && MJSWIM_CG_CERTIFIED(h->mobility);
  const int nstate = MJSWIM_HYDRO_NSTATE + (h->cg ? MJSWIM_HYDRO_NCG + n3 : 0);
  if (m->plugin_statenum[instance] != nstate) {
    return fail(P, m, instance, "the model holds %d numbers of plugin state for this instance, "
                "not %d: compiled with another build of the plugins; recompile it",
                m->plugin_statenum[instance], nstate);
  }
  if (h->cg) {
    h->L = (float*)malloc(sizeof(float) * ((size_t)n3 * (n3 - 1) / 2 + 1));
    mjtNum** vecs[] = {&h->Pinvd, &h->key, &h->r, &h->z, &h->p, &h->q};
    for (size_t k = 0; k < sizeof(vecs) / sizeof(vecs[0]); k++) {
      *vecs[k] = (mjtNum*)malloc(sizeof(mjtNum) * n3);
    }
    if (!h->L || !h->Pinvd || !h->key || !h->r || !h->z || !h->p || !h->q) {
      return fail(P, m, instance, "out of memory for %d spheres", n);
    }
  }
  if (h->certify) {
    h->Mref = (float*)malloc(sizeof(float) * ((size_t)n3 * (n3 + 1) / 2));
    h->sc = (mjtNum*)malloc(sizeof(mjtNum) * n3);
    if (!h->Mref || !h->sc) return fail(P, m, instance, "out of memory for %d spheres", n);
    for (int k = 0; k < n3; k++) h->sc[k] = 1.0 / sqrt(h->self[k / 3]);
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
  const char* s = nodes;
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
      if (next_token(&s, name, sizeof(name)) <= 0 || (*ends[e] = movable_body(m, name)) < 0) {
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

/* Pair coefficients (A, B) of the free-space block A I + B r r^T / r^2, as
 * hydro.pair_coefficients, from inv_r = 1 / r (a wall model's free part, h->free). */
static MJSWIM_INLINE void pair(const Hydro* h, int i, int j, mjtNum inv_r, mjtNum* A,
                                mjtNum* B) {
  const mjtNum cr = h->c * inv_r;
  if (h->free == MJSWIM_MOBILITY_OSEEN) {
    *A = *B = cr;
  } else if (h->free == MJSWIM_MOBILITY_RPY) {
    const mjtNum s = (h->a[i] * h->a[i] + h->a[j] * h->a[j]) * inv_r * inv_r;
    *A = cr * (1.0 + s / 3.0);
    *B = cr * (1.0 - s);
  } else {
    *A = *B = 0.0;
  }
}

/* The centres x (3n) by coordinate into h->xs: x0[n] x1[n] x2[n], so that the assembly's loops
 * over the spheres j < i read consecutive numbers. */
static void by_coordinate(const Hydro* h, const mjtNum* x) {
  const int n = h->n;
  mjtNum* restrict xs = h->xs;
  for (int i = 0; i < n; i++) {
    xs[i] = x[3 * i];
    xs[n + i] = x[3 * i + 1];
    xs[2 * n + i] = x[3 * i + 2];
  }
}

/* The self block of sphere i above the wall (hydro.self_blocks: Swan & Brady's, q = a_i / z_i)
 * into its rows of M (lower triangle). */
static MJSWIM_INLINE void wall_self(const Hydro* h, int i, mjtNum z, mjtNum* Mi, int n3) {
  const mjtNum q = h->a[i] / z, q3 = q * q * q;
  const mjtNum par = 1.0 - 9.0 / 16.0 * q + q3 / 8.0 - q3 * q * q / 16.0;
  const mjtNum perp = 1.0 - 9.0 / 8.0 * q + q3 / 2.0 - q3 * q * q / 8.0;
  const mjtNum diag[3] = {h->self[i] * par, h->self[i] * par, h->self[i] * perp};
  for (int p = 0; p < 3; p++) {
    for (int c = 0; c <= p; c++) Mi[p * n3 + 3 * i + c] = p == c ? diag[p] : 0.0;
  }
}

/* The coefficients of the pair blocks of sphere i with every j < i above the wall (see
 * hydro_mobility_wall) into co (7 arrays of n: A, B / r^2, and the image's cI, cRR, cRe, ceR,
 * cee times 1 / (8 pi mu)); rpy: with Faxen's terms (al, be: a^2 / 6 of the receiving sphere j
 * and the forcing sphere i).  One loop without branches once rpy is a constant, in a function
 * of its own for each model (wall_coefficients_rpy, _oseen) whose restrict arguments tell the
 * vectoriser that its twelve arrays do not overlap. */
static MJSWIM_INLINE void wall_coefficients(
    int i, int rpy, mjtNum c8, const mjtNum* restrict X0, const mjtNum* restrict X1,
    const mjtNum* restrict X2, const mjtNum* restrict a, const mjtNum* restrict fax,
    mjtNum* restrict cA, mjtNum* restrict cB, mjtNum* restrict c0, mjtNum* restrict c1,
    mjtNum* restrict c2, mjtNum* restrict c3, mjtNum* restrict c4) {
  const mjtNum xi0 = X0[i], xi1 = X1[i], hf = X2[i], ai2 = a[i] * a[i], be = fax[i];
  for (int j = 0; j < i; j++) {
    /* free space: A I + B d d^T / r^2, d = x_i - x_j (pair(), by the model) */
    const mjtNum d0 = xi0 - X0[j], d1 = xi1 - X1[j], d2 = hf - X2[j];
    const mjtNum r2 = d0 * d0 + d1 * d1 + d2 * d2;
    const mjtNum inv_r = 1.0 / sqrt(r2);
    const mjtNum cr = c8 * inv_r;
    if (rpy) {
      const mjtNum s = (a[j] * a[j] + ai2) * inv_r * inv_r;
      cA[j] = cr * (1.0 + s / 3.0);
      cB[j] = cr * (1.0 - s) * inv_r * inv_r;
    } else {
      cA[j] = cr;
      cB[j] = cr * inv_r * inv_r;
    }
    /* the image, R = x_j - x_i*: (-d0, -d1, t + h) */
    const mjtNum t = X2[j], R3 = t + hf;
    const mjtNum u1 = 1.0 / sqrt(d0 * d0 + d1 * d1 + R3 * R3);
    const mjtNum u2 = u1 * u1, u3 = u1 * u2, u5 = u3 * u2;
    mjtNum cI = -u1 - 2.0 * hf * t * u3;
    mjtNum cRR = -u3 + 6.0 * hf * t * u5;
    mjtNum cRe = 2.0 * hf * u3 - 12.0 * hf * t * R3 * u5;
    mjtNum ceR = 2.0 * hf * u3;
    mjtNum cee = -4.0 * hf * hf * u3;
    if (rpy) {  /* Faxen's Laplacians: al on the receiving sphere j, be on the forcing one i */
      const mjtNum al = fax[j], ab = al * be;
      const mjtNum u7 = u5 * u2, u9 = u7 * u2, R3s = R3 * R3;
      cI = cI + al * (-2.0 * u3 + 12.0 * hf * R3 * u5) + be * (-2.0 * u3 + 12.0 * t * R3 * u5)
           + ab * (24.0 * u5 - 120.0 * R3s * u7);
      cRR = cRR + al * (6.0 * u5 - 60.0 * hf * R3 * u7) + be * (6.0 * u5 - 60.0 * t * R3 * u7)
            + ab * (-120.0 * u7 + 840.0 * R3s * u9);
      cRe = cRe + al * (-12.0 * hf * u5 + 120.0 * hf * R3s * u7)
            + be * (-(24.0 * t + 12.0 * hf) * u5 + 120.0 * t * R3s * u7)
            + ab * (480.0 * R3 * u7 - 1680.0 * R3s * R3 * u9);
      ceR = ceR + (al - be) * 12.0 * hf * u5 - ab * 240.0 * R3 * u7;
      cee = cee - al * 48.0 * hf * R3 * u5 + be * 24.0 * R3 * (hf - t) * u5
            + ab * (-96.0 * u5 + 720.0 * R3s * u7);
    }
    c0[j] = c8 * cI;
    c1[j] = c8 * cRR;
    c2[j] = c8 * cRe;
    c3[j] = c8 * ceR;
    c4[j] = c8 * cee;
  }
}

#define WALL_COEFFICIENTS(name, rpy)                                                          \
  static __attribute__((noinline)) void name(                                                 \
      int i, mjtNum c8, const mjtNum* restrict X0, const mjtNum* restrict X1,                 \
      const mjtNum* restrict X2, const mjtNum* restrict a, const mjtNum* restrict fax,        \
      mjtNum* restrict cA, mjtNum* restrict cB, mjtNum* restrict c0, mjtNum* restrict c1,     \
      mjtNum* restrict c2, mjtNum* restrict c3, mjtNum* restrict c4) {                        \
    wall_coefficients(i, rpy, c8, X0, X1, X2, a, fax, cA, cB, c0, c1, c2, c3, c4);            \
  }
WALL_COEFFICIENTS(wall_coefficients_rpy, 1)
WALL_COEFFICIENTS(wall_coefficients_oseen, 0)
#undef WALL_COEFFICIENTS

/* Lower triangle of the mobility of a wall model (hydro.mobility_3n): the self blocks of
 * hydro.self_blocks, and below the diagonal, at row i > j, the transpose of
 * hydro.pair_blocks(x_j, x_i), as mobility_3n writes it: the free-space block (symmetric), with
 * d = x_i - x_j, A I + B d d^T / r^2, plus the wall's image (hydro.wall_image_blocks) of the force
 * on sphere i seen at sphere j: with R = x_j - x_i* (x_i* the mirror image of x_i), t = z_j,
 * h = z_i, R3 = t + h, the block  cI I + cRR R R^T + cRe R e_z^T + ceR e_z R^T + cee e_z e_z^T
 * (its entry (c, p) into M's (p, c)), the coefficients in the order of the Python terms
 * (wall_coefficients, into h->co). */
static void hydro_mobility_wall(const Hydro* h, const mjtNum* x, mjtNum* M) {
  const int n = h->n, n3 = 3 * n;
  by_coordinate(h, x);
  const mjtNum* restrict X0 = h->xs;
  const mjtNum* restrict X1 = h->xs + n;
  const mjtNum* restrict X2 = h->xs + 2 * n;
  mjtNum* restrict co = h->co;
  for (int i = 0; i < n; i++) {
    mjtNum* restrict Mi = M + (size_t)(3 * i) * n3;
    wall_self(h, i, X2[i], Mi, n3);
    mjtNum* cA = co;
    mjtNum* cB = co + n;
    mjtNum* k0 = co + 2 * n;
    mjtNum* k1 = co + 3 * n;
    mjtNum* k2 = co + 4 * n;
    mjtNum* k3 = co + 5 * n;
    mjtNum* k4 = co + 6 * n;
    (h->mobility == MJSWIM_MOBILITY_RPY_WALL ? wall_coefficients_rpy : wall_coefficients_oseen)(
        i, h->c, X0, X1, X2, h->a, h->fax, cA, cB, k0, k1, k2, k3, k4);
    mjtNum* restrict R0w = Mi;
    mjtNum* restrict R1w = Mi + n3;
    mjtNum* restrict R2w = Mi + 2 * n3;
    const mjtNum xi0 = X0[i], xi1 = X1[i], hf = X2[i];
    for (int j = 0; j < i; j++) {
      const mjtNum d0 = xi0 - X0[j], d1 = xi1 - X1[j], d2 = hf - X2[j];
      const mjtNum R0 = -d0, R1 = -d1, R2 = X2[j] + hf;
      const mjtNum A = cA[j], Br2 = cB[j];
      /* M[3i+p][3j+c] = (Br2 d_c d_p + A [c = p]) + (k1 R_c R_p + k0 [c = p] + k2 R_c [p = z]
       *                 + k3 R_p [c = z] + k4 [c = p = z]) */
      mjtNum* restrict m0 = R0w + 3 * j;
      mjtNum* restrict m1 = R1w + 3 * j;
      mjtNum* restrict m2 = R2w + 3 * j;
      m0[0] = (Br2 * (d0 * d0) + A) + (k1[j] * (R0 * R0) + k0[j]);
      m0[1] = Br2 * (d1 * d0) + k1[j] * (R1 * R0);
      m0[2] = Br2 * (d2 * d0) + (k1[j] * (R2 * R0) + k3[j] * R0);
      m1[0] = Br2 * (d0 * d1) + k1[j] * (R0 * R1);
      m1[1] = (Br2 * (d1 * d1) + A) + (k1[j] * (R1 * R1) + k0[j]);
      m1[2] = Br2 * (d2 * d1) + (k1[j] * (R2 * R1) + k3[j] * R1);
      m2[0] = Br2 * (d0 * d2) + (k1[j] * (R0 * R2) + k2[j] * R0);
      m2[1] = Br2 * (d1 * d2) + (k1[j] * (R1 * R2) + k2[j] * R1);
      m2[2] = (Br2 * (d2 * d2) + A) + ((((k1[j] * (R2 * R2) + k0[j]) + k2[j] * R2)
                                        + k3[j] * R2) + k4[j]);
    }
  }
}

/* Lower triangle of the (3n x 3n) mobility of hydro.mobility_3n at centres x (3n): row by row,
 * first the pair coefficients of sphere i with every j < i (A_j, and B_j / r^2 in w, room for 2n),
 * then the blocks.  A wall model: hydro_mobility_wall. */
static void hydro_mobility(const Hydro* h, const mjtNum* x, mjtNum* M, mjtNum* w) {
  if (h->wall) {
    hydro_mobility_wall(h, x, M);
    return;
  }
  const int n = h->n, n3 = 3 * n;
  mjtNum* restrict A = w;
  mjtNum* restrict Br2 = w + n;
  by_coordinate(h, x);
  const mjtNum* restrict X0 = h->xs;
  const mjtNum* restrict X1 = h->xs + n;
  const mjtNum* restrict X2 = h->xs + 2 * n;
  const mjtNum* restrict a = h->a;
  const mjtNum c = h->c;
  for (int i = 0; i < n; i++) {
    mjtNum* restrict Mi = M + (size_t)(3 * i) * n3;
    const mjtNum self = h->self[i];
    for (int p = 0; p < 3; p++) {
      for (int q = 0; q <= p; q++) Mi[p * n3 + 3 * i + q] = p == q ? self : 0.0;
    }
    const mjtNum xi0 = X0[i], xi1 = X1[i], xi2 = X2[i];
    /* the coefficients as pair(), in loops of their own per model (so that they vectorise) */
    if (h->free == MJSWIM_MOBILITY_RPY) {
      const mjtNum ai2 = a[i] * a[i];
      for (int j = 0; j < i; j++) {
        const mjtNum d0 = X0[j] - xi0, d1 = X1[j] - xi1, d2 = X2[j] - xi2;
        const mjtNum inv_r = 1.0 / sqrt(d0 * d0 + d1 * d1 + d2 * d2);
        const mjtNum cr = c * inv_r, s = (ai2 + a[j] * a[j]) * inv_r * inv_r;
        A[j] = cr * (1.0 + s / 3.0);
        Br2[j] = cr * (1.0 - s) * inv_r * inv_r;
      }
    } else if (h->free == MJSWIM_MOBILITY_OSEEN) {
      for (int j = 0; j < i; j++) {
        const mjtNum d0 = X0[j] - xi0, d1 = X1[j] - xi1, d2 = X2[j] - xi2;
        const mjtNum inv_r = 1.0 / sqrt(d0 * d0 + d1 * d1 + d2 * d2);
        const mjtNum cr = c * inv_r;
        A[j] = cr;
        Br2[j] = cr * inv_r * inv_r;
      }
    } else {
      for (int j = 0; j < i; j++) A[j] = Br2[j] = 0.0;
    }
    mjtNum* restrict R0 = Mi;
    mjtNum* restrict R1 = Mi + n3;
    mjtNum* restrict R2 = Mi + 2 * n3;
    for (int j = 0; j < i; j++) {  /* the block A I + (B / r^2) d d^T, d = x_j - x_i */
      const mjtNum d0 = X0[j] - xi0, d1 = X1[j] - xi1, d2 = X2[j] - xi2;
      const mjtNum b0 = Br2[j] * d0, b1 = Br2[j] * d1, b2 = Br2[j] * d2, Aj = A[j];
      R0[3 * j] = Aj + b0 * d0;
      R0[3 * j + 1] = b0 * d1;
      R0[3 * j + 2] = b0 * d2;
      R1[3 * j] = b1 * d0;
      R1[3 * j + 1] = Aj + b1 * d1;
      R1[3 * j + 2] = b1 * d2;
      R2[3 * j] = b2 * d0;
      R2[3 * j + 1] = b2 * d1;
      R2[3 * j + 2] = Aj + b2 * d2;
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

/*---------------------------------- the cg solve ---------------------------------------------*/

/* Pairs of doubles (GCC's vector extension, which gcc and clang share): the kernels below
 * work on two consecutive columns at a time in SSE2 (or any target's) vector registers, every
 * pair of columns in the same order whatever the target, so the bits are the target's
 * arithmetic's alone. */
#if !(defined(__GNUC__) || defined(__clang__))
#error "mjswim's hydro.c needs GCC's vector extension (gcc or clang)"
#endif
typedef double pair_t __attribute__((vector_size(16)));

static MJSWIM_INLINE pair_t load2(const mjtNum* a) {
  pair_t v;
  memcpy(&v, a, sizeof(v));
  return v;
}

static MJSWIM_INLINE pair_t load2f(const float* a) { return (pair_t){a[0], a[1]}; }

static MJSWIM_INLINE void store2(mjtNum* a, pair_t v) { memcpy(a, &v, sizeof(v)); }

/* q = M p, M symmetric (n x n) by its lower triangle, four rows at a time: rows r..r+3 give
 * q_r..q_r+3 their parts left of the block (dot products in pairs of partial sums) and add
 * M_rc p_r + ... + M_r+3,c p_r+3 to every q_c left of it, so that p_c and q_c are read once per
 * four rows; then the 4 x 4 block on the diagonal; the last n mod 4 rows one by one. */
static void symv(const mjtNum* restrict M, int n, const mjtNum* restrict p, mjtNum* restrict q) {
  for (int r = 0; r < n; r++) q[r] = 0;
  int r = 0;
  for (; r + 4 <= n; r += 4) {
    const mjtNum* restrict M0 = M + (size_t)r * n;
    const mjtNum* restrict M1 = M0 + n;
    const mjtNum* restrict M2 = M1 + n;
    const mjtNum* restrict M3 = M2 + n;
    const pair_t p0 = {p[r], p[r]}, p1 = {p[r + 1], p[r + 1]};
    const pair_t p2 = {p[r + 2], p[r + 2]}, p3 = {p[r + 3], p[r + 3]};
    pair_t s0 = {0, 0}, s1 = {0, 0}, s2 = {0, 0}, s3 = {0, 0};
    for (int c = 0; c < r; c += 2) {  /* r is a multiple of 4 */
      const pair_t pc = load2(p + c);
      const pair_t m0 = load2(M0 + c), m1 = load2(M1 + c);
      const pair_t m2 = load2(M2 + c), m3 = load2(M3 + c);
      s0 += m0 * pc;
      s1 += m1 * pc;
      s2 += m2 * pc;
      s3 += m3 * pc;
      store2(q + c, load2(q + c) + ((m0 * p0 + m1 * p1) + (m2 * p2 + m3 * p3)));
    }
    mjtNum t[4] = {s0[0] + s0[1], s1[0] + s1[1], s2[0] + s2[1], s3[0] + s3[1]};
    const mjtNum* rows[4] = {M0, M1, M2, M3};
    for (int a = 0; a < 4; a++) {
      for (int b = 0; b < a; b++) {
        t[a] += rows[a][r + b] * p[r + b];
        q[r + b] += rows[a][r + b] * p[r + a];
      }
      q[r + a] += t[a] + rows[a][r + a] * p[r + a];
    }
  }
  for (; r < n; r++) {
    const mjtNum* restrict Mr = M + (size_t)r * n;
    const mjtNum pr = p[r];
    mjtNum s = 0;
    for (int c = 0; c < r; c++) {
      s += Mr[c] * p[c];
      q[c] += Mr[c] * pr;
    }
    q[r] += s + Mr[r] * pr;
  }
}

/* z = P^-1 r from P = L D L^T (h->L, h->Pinvd; single-precision entries, double arithmetic):
 * both triangular solves by rows of L, so that every pass reads L in storage order, and four
 * rows at a time, so that z is read once per four rows (forward: four dot products with the
 * solved part, then the 4 x 4 triangle; backward: the triangle, then the four rows' updates of
 * every z_c left of it); the rows that do not fill a block one by one. */
static void factor_solve(const float* restrict L, const mjtNum* restrict invd, int n,
                         const mjtNum* restrict r, mjtNum* restrict z) {
#define ROW(k) (L + (size_t)(k) * ((k) - 1) / 2)
  int k = 0;
  for (; k < n && k < 4; k++) {
    const float* restrict Lk = ROW(k);
    mjtNum s = 0;
    for (int c = 0; c < k; c++) s += Lk[c] * z[c];
    z[k] = r[k] - s;
  }
  for (; k + 4 <= n; k += 4) {  /* k is a multiple of 4 */
    const float* restrict L0 = ROW(k);
    const float* restrict L1 = ROW(k + 1);
    const float* restrict L2 = ROW(k + 2);
    const float* restrict L3 = ROW(k + 3);
    pair_t s0 = {0, 0}, s1 = {0, 0}, s2 = {0, 0}, s3 = {0, 0};
    for (int c = 0; c < k; c += 2) {
      const pair_t zc = load2(z + c);
      s0 += load2f(L0 + c) * zc;
      s1 += load2f(L1 + c) * zc;
      s2 += load2f(L2 + c) * zc;
      s3 += load2f(L3 + c) * zc;
    }
    z[k] = r[k] - (s0[0] + s0[1]);
    z[k + 1] = r[k + 1] - ((s1[0] + s1[1]) + L1[k] * z[k]);
    z[k + 2] = r[k + 2] - ((s2[0] + s2[1]) + (L2[k] * z[k] + L2[k + 1] * z[k + 1]));
    z[k + 3] = r[k + 3] - ((s3[0] + s3[1]) + (L3[k] * z[k] + L3[k + 1] * z[k + 1]
                                              + L3[k + 2] * z[k + 2]));
  }
  for (; k < n; k++) {
    const float* restrict Lk = ROW(k);
    mjtNum s = 0;
    for (int c = 0; c < k; c++) s += Lk[c] * z[c];
    z[k] = r[k] - s;
  }
  for (k = 0; k < n; k++) z[k] *= invd[k];
  /* L^T z = .: z_k final, then out of the rows above; rows above the last multiple of 4 first */
  for (k = n - 1; k >= 4 && (k + 1) % 4; k--) {
    const float* restrict Lk = ROW(k);
    const mjtNum zk = z[k];
    for (int c = 0; c < k; c++) z[c] -= Lk[c] * zk;
  }
  for (; k >= 7; k -= 4) {  /* rows b .. b+3, b = k - 3 a multiple of 4 */
    const int b = k - 3;
    const float* restrict L0 = ROW(b);
    const float* restrict L1 = ROW(b + 1);
    const float* restrict L2 = ROW(b + 2);
    const float* restrict L3 = ROW(b + 3);
    z[b + 2] -= L3[b + 2] * z[b + 3];
    z[b + 1] -= L3[b + 1] * z[b + 3] + L2[b + 1] * z[b + 2];
    z[b] -= L3[b] * z[b + 3] + L2[b] * z[b + 2] + L1[b] * z[b + 1];
    const pair_t z0 = {z[b], z[b]}, z1 = {z[b + 1], z[b + 1]};
    const pair_t z2 = {z[b + 2], z[b + 2]}, z3 = {z[b + 3], z[b + 3]};
    for (int c = 0; c < b; c += 2) {
      store2(z + c, load2(z + c) - ((load2f(L0 + c) * z0 + load2f(L1 + c) * z1)
                                    + (load2f(L2 + c) * z2 + load2f(L3 + c) * z3)));
    }
  }
  for (; k > 0; k--) {
    const float* restrict Lk = ROW(k);
    const mjtNum zk = z[k];
    for (int c = 0; c < k; c++) z[c] -= Lk[c] * zk;
  }
#undef ROW
}

/* Factorise M at the centres x: its factor in h->M (double, the step's exact solve when x is
 * the step's own) and, rounded, in h->L; with a certificate to carry, M itself, rounded, in
 * h->Mref, and h->rho.  The row whose pivot fails, or -1. */
static int factor_at(Hydro* h, const mjtNum* x, mjtNum* pivot) {
  const int n3 = 3 * h->n;
  hydro_mobility(h, x, h->M, h->w);
  if (h->certify) {
    mjtNum* restrict sum = h->q;
    for (int k = 0; k < n3; k++) sum[k] = 0;
    for (int r = 0; r < n3; r++) {
      const mjtNum* Mr = h->M + (size_t)r * n3;
      float* Fr = h->Mref + (size_t)r * (r + 1) / 2;
      mjtNum acc = 0;
      for (int c = 0; c < r; c++) {
        Fr[c] = (float)Mr[c];
        const mjtNum e = fabs(Mr[c]) * h->sc[c];
        acc += e;
        sum[c] += e * h->sc[r];
      }
      Fr[r] = (float)Mr[r];
      sum[r] += (acc + fabs(Mr[r]) * h->sc[r]) * h->sc[r];
    }
    h->rho = 0;
    for (int k = 0; k < n3; k++) h->rho = sum[k] > h->rho ? sum[k] : h->rho;
    h->sigma = 0;
  }
  const int row = cholesky(h->M, n3, h->Pinvd, h->w, pivot);
  h->have_key = row < 0;
  if (row >= 0) return row;
  memcpy(h->key, x, sizeof(mjtNum) * n3);
  for (int k = 1; k < n3; k++) {
    const mjtNum* Mk = h->M + (size_t)k * n3;
    float* Lk = h->L + (size_t)k * (k - 1) / 2;
    for (int c = 0; c < k; c++) Lk[c] = (float)Mk[c];
  }
  return -1;
}

/* The certificate of the reference (plugin.CG_CERTIFIED), from h->M holding the double factor
 * of M at the reference h->key (factor_at; destroyed here): theta >= lambda_min(K_ref),
 * K = D^-1/2 M D^-1/2, by inverse iteration with the factor from a fixed start (so that sigma is
 * a function of x_ref alone), then h->sigma the first of MJSWIM_CG_MARGIN_FRACTIONS times theta
 * at which M - sigma D, assembled again at the reference, factorises with every pivot > 0, or 0. */
static void certify_reference(Hydro* h) {
  const int n3 = 3 * h->n;
  const mjtNum* sc = h->sc;
  mjtNum* restrict z = h->r;
  mjtNum* restrict y = h->z;
  uint32_t seed = 2463534242u;
  for (int k = 0; k < n3; k++) {  /* xorshift: every mode of K in the start, the same bits */
    seed ^= seed << 13;
    seed ^= seed >> 17;
    seed ^= seed << 5;
    z[k] = (mjtNum)seed / 4294967296.0 - 0.5;
  }
  mjtNum mu = 0;  /* the Rayleigh quotient of K^-1 = D^1/2 M^-1 D^1/2 at z, <= 1 / lambda_min */
  for (int it = 0; it < MJSWIM_CG_ESTIMATE_ITERATIONS; it++) {
    const mjtNum zz = dot(z, z, n3);
    for (int k = 0; k < n3; k++) y[k] = z[k] / sc[k];
    cholesky_solve(h->M, h->Pinvd, n3, y, y);
    for (int k = 0; k < n3; k++) y[k] /= sc[k];
    mu = dot(z, y, n3) / zz;
    const mjtNum norm = sqrt(dot(y, y, n3));
    for (int k = 0; k < n3; k++) z[k] = y[k] / norm;
  }
  const mjtNum theta = 1.0 / mu;
  const mjtNum fractions[] = {MJSWIM_CG_MARGIN_FRACTIONS};
  h->sigma = 0;
  for (int f = 0; f < MJSWIM_CG_NMARGIN && theta > 0; f++) {
    const mjtNum sigma = fractions[f] * theta;
    hydro_mobility(h, h->key, h->M, h->w);
    for (int r = 0; r < n3; r++) h->M[(size_t)r * n3 + r] -= sigma * h->self[r / 3];
    mjtNum pivot;
    if (cholesky(h->M, n3, h->q, h->w, &pivot) < 0) {
      h->sigma = sigma;
      return;
    }
  }
}

/* Pairs of bits: |v| of a pair_t by clearing the sign bits. */
typedef int64_t bits_t __attribute__((vector_size(16)));

static MJSWIM_INLINE pair_t abs2(pair_t v) {
  return (pair_t)((bits_t)v & (bits_t){INT64_MAX, INT64_MAX});
}

/* 1 if M (h->M, assembled at the step's centres) is certified positive definite: with
 * E = M - Mref, max_r sum_c |E_rc| sc_r sc_c (a bound on ||D^-1/2 E D^-1/2||_2) below h->sigma
 * less the rounding allowance MJSWIM_CG_ROUNDING (3n)^2 eps and the single-precision rounding of
 * Mref, at most FLT_EPSILON / 2 of each entry, FLT_EPSILON rho (plugin.CG_CERTIFIED).  The sums
 * four rows at a time, as symv. */
static int certified(Hydro* h) {
  const int n = 3 * h->n;
  const mjtNum* restrict M = h->M;
  const float* restrict F = h->Mref;
  const mjtNum* restrict sc = h->sc;
  mjtNum* restrict sum = h->q;
  const mjtNum room = h->sigma - MJSWIM_CG_ROUNDING * (mjtNum)n * n * DBL_EPSILON
                      - FLT_EPSILON * h->rho;
  if (!(room > 0)) return 0;
  for (int k = 0; k < n; k++) sum[k] = 0;
  int r = 0;
  for (; r + 4 <= n; r += 4) {
    const mjtNum* restrict M0 = M + (size_t)r * n;
    const mjtNum* restrict M1 = M0 + n;
    const mjtNum* restrict M2 = M1 + n;
    const mjtNum* restrict M3 = M2 + n;
    const float* restrict F0 = F + (size_t)r * (r + 1) / 2;
    const float* restrict F1 = F0 + r + 1;
    const float* restrict F2 = F1 + r + 2;
    const float* restrict F3 = F2 + r + 3;
    const pair_t s0 = {sc[r], sc[r]}, s1 = {sc[r + 1], sc[r + 1]};
    const pair_t s2 = {sc[r + 2], sc[r + 2]}, s3 = {sc[r + 3], sc[r + 3]};
    pair_t a0 = {0, 0}, a1 = {0, 0}, a2 = {0, 0}, a3 = {0, 0};
    for (int c = 0; c < r; c += 2) {  /* r is a multiple of 4 */
      const pair_t w = load2(sc + c);
      const pair_t e0 = abs2(load2(M0 + c) - load2f(F0 + c)) * w;
      const pair_t e1 = abs2(load2(M1 + c) - load2f(F1 + c)) * w;
      const pair_t e2 = abs2(load2(M2 + c) - load2f(F2 + c)) * w;
      const pair_t e3 = abs2(load2(M3 + c) - load2f(F3 + c)) * w;
      a0 += e0;
      a1 += e1;
      a2 += e2;
      a3 += e3;
      store2(sum + c, load2(sum + c) + ((e0 * s0 + e1 * s1) + (e2 * s2 + e3 * s3)));
    }
    mjtNum t[4] = {a0[0] + a0[1], a1[0] + a1[1], a2[0] + a2[1], a3[0] + a3[1]};
    const mjtNum* rows[4] = {M0, M1, M2, M3};
    const float* refs[4] = {F0, F1, F2, F3};
    for (int a = 0; a < 4; a++) {
      const mjtNum sa = sc[r + a];
      for (int b = 0; b < a; b++) {
        const mjtNum e = fabs(rows[a][r + b] - refs[a][r + b]) * sc[r + b];
        t[a] += e;
        sum[r + b] += e * sa;
      }
      sum[r + a] += (t[a] + fabs(rows[a][r + a] - refs[a][r + a]) * sa) * sa;
    }
  }
  for (; r < n; r++) {
    const mjtNum* restrict Mr = M + (size_t)r * n;
    const float* restrict Fr = F + (size_t)r * (r + 1) / 2;
    const mjtNum sr = sc[r];
    mjtNum acc = 0;
    for (int c = 0; c < r; c++) {
      const mjtNum e = fabs(Mr[c] - Fr[c]) * sc[c];
      acc += e;
      sum[c] += e * sr;
    }
    sum[r] += (acc + fabs(Mr[r] - Fr[r]) * sr) * sr;
  }
  mjtNum worst = 0;
  for (int k = 0; k < n; k++) worst = sum[k] > worst ? sum[k] : worst;
  return worst < room;
}

/* Squared norm of r weighted by the isolated mobility D = diag(self_i): sum_k r_k^2 / self_k. */
static mjtNum drag_norm2(const Hydro* h, const mjtNum* r) {
  mjtNum s = 0;
  for (int i = 0; i < h->n; i++) s += dot(r + 3 * i, r + 3 * i, 3) / h->self[i];
  return s;
}

/* h->y = M^-1 h->v at the centres h->x by conjugate gradients on M, from y = 0, preconditioned
 * by the factor of P, M at the reference centres x_ref in the state st (HYDRO_CG_FIELDS), to
 *
 *   |r|_D^-1 <= MJSWIM_CG_TOLERANCE |v|_D^-1,  r = v - M y,  D = diag(1 / (6 pi mu a_i)),
 *
 * the residual weighted by the isolated drag (plugin.CG_TOLERANCE says what that bounds).
 *
 * P is renewed at the step's own centres, which solves the step exactly, where there is no
 * reference (after a reset), where a sphere has moved MJSWIM_CG_REFERENCE_SHIFT radii from its
 * reference relative to the spheres' mean displacement (a translation leaves M as it is; above
 * a wall only one parallel to it), where a certificate of definiteness is needed and M has none
 * (certified) while the reference has one to give, or where cg does not converge in
 * MJSWIM_CG_MAX_ITERATIONS (or meets p^T M p <= 0, which M positive definite excludes): that
 * factorisation is the definiteness check, the same as solver="cholesky" makes.  A step that
 * needs a certificate where the reference has none to give (sigma = 0: near a loss of
 * definiteness) factorises M and solves exactly, keeping its reference: as solver="cholesky".  P (and the certificate) is a cache in plugin_data, recomputed
 * from x_ref when it is another's (a state set from another run), so that the force is a
 * function of the state alone.  Returns -1, or the row of M whose pivot failed (its value in
 * *pivot). */
static int solve_cg(Hydro* h, mjtNum* st, mjtNum* pivot) {
  const int n = h->n, n3 = 3 * n;
  const mjtNum* restrict x = h->x;
  const mjtNum* restrict v = h->v;
  mjtNum* restrict y = h->y;
  mjtNum* restrict xref = st + MJSWIM_HYDRO_STATE_XREF;
  int renew = st[MJSWIM_HYDRO_STATE_REFERENCE] == 0;
  if (!renew) {  /* M depends on the centres' differences: the mean displacement does not count */
    mjtNum t[3] = {0, 0, 0};
    for (int i = 0; i < n; i++) {
      for (int k = 0; k < 3; k++) t[k] += x[3 * i + k] - xref[3 * i + k];
    }
    for (int k = 0; k < 3; k++) t[k] /= n;
    if (h->wall) t[2] = 0;  /* the heights count */
    for (int i = 0; i < n && !renew; i++) {
      const mjtNum shift = MJSWIM_CG_REFERENCE_SHIFT * h->a[i];
      mjtNum u2 = 0;
      for (int k = 0; k < 3; k++) {
        const mjtNum u = x[3 * i + k] - xref[3 * i + k] - t[k];
        u2 += u * u;
      }
      renew = u2 > shift * shift;
    }
  }
  if (!renew && !(h->have_key && memcmp(h->key, xref, sizeof(mjtNum) * n3) == 0)) {
    renew = factor_at(h, xref, pivot) >= 0;  /* not this data's reference: refactorise it */
    if (!renew && h->certify) certify_reference(h);
  }
  int assembled = 0;
  if (!renew && h->certify) {  /* even where v = 0: the factorisation would check M */
    hydro_mobility(h, x, h->M, h->w);
    assembled = 1;
    if (!certified(h)) {
      if (h->sigma > 0) {
        renew = 1;  /* a reference here may certify the steps that follow */
      } else {      /* this reference certifies none: the step factorises, as under cholesky */
        const int row = cholesky(h->M, n3, h->invd, h->w, pivot);
        if (row >= 0) return row;
        cholesky_solve(h->M, h->invd, n3, v, y);
        st[MJSWIM_HYDRO_STATE_ITERATIONS] = 0;
        return -1;
      }
    }
  }
  if (!renew) {
    mjtNum* restrict r = h->r;
    mjtNum* restrict z = h->z;
    mjtNum* restrict p = h->p;
    mjtNum* restrict q = h->q;
    const mjtNum target = MJSWIM_CG_TOLERANCE * MJSWIM_CG_TOLERANCE * drag_norm2(h, v);
    memset(y, 0, sizeof(mjtNum) * n3);
    memcpy(r, v, sizeof(mjtNum) * n3);
    int it = 0, converged = drag_norm2(h, r) <= target;
    if (!converged) {
      if (!assembled) hydro_mobility(h, x, h->M, h->w);
      factor_solve(h->L, h->Pinvd, n3, r, z);
      memcpy(p, z, sizeof(mjtNum) * n3);
    }
    mjtNum rz = converged ? 0 : dot(r, z, n3);
    while (!converged && it < MJSWIM_CG_MAX_ITERATIONS) {
      symv(h->M, n3, p, q);
      const mjtNum pq = dot(p, q, n3);
      if (!(pq > 0)) break;
      const mjtNum alpha = rz / pq;
      for (int k = 0; k < n3; k++) {
        y[k] += alpha * p[k];
        r[k] -= alpha * q[k];
      }
      it++;
      if ((converged = drag_norm2(h, r) <= target)) break;
      factor_solve(h->L, h->Pinvd, n3, r, z);
      const mjtNum rz_next = dot(r, z, n3);
      const mjtNum beta = rz_next / rz;
      for (int k = 0; k < n3; k++) p[k] = z[k] + beta * p[k];
      rz = rz_next;
    }
    if (converged) {
      st[MJSWIM_HYDRO_STATE_ITERATIONS] = it;
      return -1;
    }
  }
  /* a new reference: this configuration, solved exactly */
  const int row = factor_at(h, x, pivot);
  if (row >= 0) return row;
  memcpy(xref, x, sizeof(mjtNum) * n3);
  st[MJSWIM_HYDRO_STATE_REFERENCE] = 1;
  st[MJSWIM_HYDRO_STATE_ITERATIONS] = 0;
  cholesky_solve(h->M, h->Pinvd, n3, v, y);
  if (h->certify) certify_reference(h);
  return -1;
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

  if (h->all_slide && !h->wall && hydro_line(m, d, h, st)) return;

  /* positions of the sphere centres, the nonzero columns of their translational Jacobians
   * (chain_jacobian, as mj_jacBody), and their velocities J qvel.
   * (6) a sphere that moves more than its radius in one step is a numerical instability, not
   * physics (swimming speeds are far below a / dt): reported before it shows as an overlap.
   * Squared lengths throughout: no square root unless a check fails. */
  const mjtNum dt2 = m->opt.timestep * m->opt.timestep;
  int on_axis[3] = {1, 1, 1};  /* every centre on the line through sphere 0 along x, y, z */
  for (int i = 0; i < n; i++) {
    const int body = h->body[i], c0 = h->chainadr[i], nc = h->chainadr[i + 1] - c0;
    mjtNum* xi = x + 3 * i;
    mjtNum* vi = v + 3 * i;
    xi[0] = xpos[3 * body];
    xi[1] = xpos[3 * body + 1];
    xi[2] = xpos[3 * body + 2];
    chain_jacobian(m, d, body, h->chain + c0, nc, jac + 3 * c0);
    mjtNum v0 = 0, v1 = 0, v2 = 0;
    for (int c = c0; c < c0 + nc; c++) {
      const mjtNum qv = qvel[h->chain[c]];
      const mjtNum* J = jac + 3 * c;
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

  /* (7) above a wall, every sphere in the fluid: its centre higher than its radius */
  if (h->wall) {
    for (int i = 0; i < n; i++) {
      if (!(x[3 * i + 2] > a[i])) { record(st, d, MJSWIM_ERR_WALL, i, -1, x[3 * i + 2]); return; }
    }
  }

  /* (4), (5) */
  if (!nodes_ok(h, d, st)) return;

  /* (3) definiteness: by the factorisation that gives the force (cg: solve_cg says how) */
  mjtNum* restrict qfrc = d->qfrc_passive;
  mjtNum pivot = 0;
  const int axis = h->wall ? -1 : on_axis[0] ? 0 : on_axis[1] ? 1 : on_axis[2] ? 2 : -1;
  if (axis >= 0) {  /* on a coordinate axis, moving along it in free space: f is along it */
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
  if (h->mobility == MJSWIM_MOBILITY_STOKES) {
    /* M = D: what the factorisation of a diagonal gives, to the bit, without it */
    for (int i = 0; i < n; i++) {
      const mjtNum inv = 1.0 / h->self[i];
      for (int k = 3 * i; k < 3 * i + 3; k++) h->y[k] = v[k] * inv;
    }
  } else if (h->cg) {
    const int row = solve_cg(h, st, &pivot);
    if (row >= 0) { record(st, d, MJSWIM_ERR_INDEFINITE, row / 3, row, pivot); return; }
  } else {
    hydro_mobility(h, x, h->M, h->w);
    const int row = cholesky(h->M, n3, h->invd, h->w, &pivot);
    if (row >= 0) { record(st, d, MJSWIM_ERR_INDEFINITE, row / 3, row, pivot); return; }
    cholesky_solve(h->M, h->invd, n3, v, h->y);
  }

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
  const char* attrs[] = {MJSWIM_HYDRO_ATTRIBUTES};
  const int n = count_tokens(config(m, instance, attrs[MJSWIM_HYDRO_BODIES]));
  return MJSWIM_HYDRO_NSTATE + (uses_cg(m, instance, n) ? MJSWIM_HYDRO_NCG + 3 * n : 0);
}

void register_hydro(void) {
  static const char* attributes[] = {MJSWIM_HYDRO_ATTRIBUTES};
  mjpPlugin p;
  mjp_defaultPlugin(&p);
  p.name = MJSWIM_HYDRO_NAME;
  p.capabilityflags |= mjPLUGIN_PASSIVE;
  p.nattribute = MJSWIM_HYDRO_NATTRIBUTE;
  p.attributes = attributes;
  p.nstate = hydro_nstate;
  p.init = hydro_init;
  p.destroy = hydro_destroy;
  p.reset = reset_state;
  p.compute = hydro_compute;
  mjp_registerPlugin(&p);
}
