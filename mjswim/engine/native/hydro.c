/*
 * mjswim.hydro (passive force): the hydrodynamic force on N spheres in 3D, exactly
 * mjswim.hydro.drag_forces: the 3x3-block mobility M (Oseen, RPY for unequal radii, or Stokes)
 * of the sphere centres, f = -(M^-1 v), plus b0_i v_i (the part of the isolated drag the model
 * carries as implicit joint damping), entered into qfrc_passive through each body's
 * translational Jacobian at its frame origin.
 *
 * The solve (plugin.SOLVERS): spheres on one line moving along it, an N x N system factorised
 * every step; stokes, M diagonal, a division; otherwise M factorised every step (its pivots the
 * definiteness check), or, for rpy at N >= MJSWIM_CG_MIN_SPHERES, conjugate gradients
 * preconditioned by the factor of M at a reference configuration kept in the plugin state,
 * (3N)^2 per iteration instead of (3N)^3 / 6 per step.
 *
 * The mobility models enter through pair(), the coefficients of the block A I + B r r^T / r^2
 * of a pair of spheres, which hydro_mobility() assembles into M, and the predicates
 * mobility_ok() and always_definite().  A model whose blocks have another form (a wall's) gets
 * its case in hydro_mobility(), and leaves the collinear reduction (solve_line, which needs
 * M's along-line block to decouple) to the free-space models; the 3D solvers take any M.
 *
 * The config is parsed at init into data owned by that mjData (d->plugin_data), together with
 * the work buffers; the step writes only into its own mjData.  The first error is recorded in
 * the instance's plugin state [code, time, i, j, value] (common.h), which reset zeroes and
 * mj_getState / mujoco.rollout carry with the rest of the state; after it the instance adds no
 * force.
 */
#include "common.h"

typedef struct {
  int n;              /* spheres */
  int mobility;       /* MJSWIM_MOBILITY_* */
  int cg;             /* solve by conjugate gradients (the state holds HYDRO_CG_FIELDS, x_ref) */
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
  /* cg only */
  float* L;           /* the unit lower factor L of P = L D L^T, M at the reference configuration,
                       * rows packed below the diagonal (3n (3n - 1) / 2), in single precision:
                       * a preconditioner needs no more, and the solves read half the bytes */
  mjtNum* Pinvd;      /* (3n) D^-1, reciprocals of P's pivots */
  mjtNum* key;        /* (3n) the reference configuration P was factorised at */
  int have_key;       /* P and key hold a factor (a cache: the state's x_ref says which) */
  mjtNum *r, *z, *p, *q;  /* (3n) cg vectors */
} Hydro;

static void hydro_free(Hydro* h) {
  if (!h) return;
  void* buffers[] = {h->body, h->a, h->b0, h->self, h->chainadr, h->chain, h->slide,
                     h->node_qpos, h->node_a, h->node_b, h->x, h->v, h->y, h->jac, h->M, h->xl,
                     h->vl, h->jl, h->invd, h->w, h->L, h->Pinvd, h->key, h->r, h->z, h->p,
                     h->q};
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

/* The mobility model named by the attribute, -1 if none is. */
static int mobility_code(const char* name) {
  const char* names[] = {MJSWIM_MOBILITY_NAMES};
  for (int k = 0; k < MJSWIM_NMOBILITY; k++) {
    if (strcmp(name, names[k]) == 0) return k;
  }
  return -1;
}

/* The models this plugin computes. */
static int mobility_ok(int mobility) {
  return mobility == MJSWIM_MOBILITY_OSEEN || mobility == MJSWIM_MOBILITY_RPY ||
         mobility == MJSWIM_MOBILITY_STOKES;
}

/* The models whose mobility is positive definite in every configuration that passes the overlap
 * check, so that a solve needs no factorisation to tell (Zuk et al. 2014 for rpy): cg's. */
static int always_definite(int mobility) { return mobility == MJSWIM_MOBILITY_RPY; }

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
  if (!always_definite(mobility)) return 0;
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

  /* mobility, solver */
  const char* mob = config(m, instance, attrs[MJSWIM_HYDRO_MOBILITY]);
  h->mobility = mobility_code(mob);
  if (!mobility_ok(h->mobility)) {
    return fail(P, m, instance, "attribute 'mobility'=\"%s\": choose oseen, rpy or stokes", mob);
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
  if (code == MJSWIM_SOLVER_CG && !always_definite(h->mobility)) {
    return fail(P, m, instance, "attribute 'solver'=\"cg\" needs a mobility that is positive "
                "definite wherever the spheres do not overlap (rpy); %s's definiteness is checked "
                "by the pivots of solver=\"cholesky\"", mob);
  }
  h->cg = uses_cg(m, instance, n);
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

/* Lower triangle of the (3n x 3n) mobility of hydro.mobility_3n at centres x (3n): row by row,
 * first the pair coefficients of sphere i with every j < i (A_j, and B_j / r^2 in w, room for 2n),
 * then the blocks. */
static void hydro_mobility(const Hydro* h, const mjtNum* x, mjtNum* M, mjtNum* w) {
  const int n = h->n, n3 = 3 * n;
  mjtNum* restrict A = w;
  mjtNum* restrict Br2 = w + n;
  for (int i = 0; i < n; i++) {
    mjtNum* Mi = M + (size_t)(3 * i) * n3;
    const mjtNum self = h->self[i];
    for (int p = 0; p < 3; p++) {
      for (int q = 0; q <= p; q++) Mi[p * n3 + 3 * i + q] = p == q ? self : 0.0;
    }
    const mjtNum* xi = x + 3 * i;
    for (int j = 0; j < i; j++) {
      const mjtNum* xj = x + 3 * j;
      const mjtNum d0 = xj[0] - xi[0], d1 = xj[1] - xi[1], d2 = xj[2] - xi[2];
      const mjtNum inv_r = 1.0 / sqrt(d0 * d0 + d1 * d1 + d2 * d2);
      mjtNum B;
      pair(h, i, j, inv_r, A + j, &B);
      Br2[j] = B * inv_r * inv_r;
    }
    for (int j = 0; j < i; j++) {
      const mjtNum* xj = x + 3 * j;
      const mjtNum dx[3] = {xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]};
      for (int p = 0; p < 3; p++) {
        mjtNum* row = Mi + p * n3 + 3 * j;
        for (int q = 0; q < 3; q++) row[q] = (p == q ? A[j] : 0.0) + Br2[j] * dx[p] * dx[q];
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

/*---------------------------------- the cg solve ---------------------------------------------*/

/* q = M p, M symmetric (n x n) by its lower triangle: row r gives q_r its part up to the
 * diagonal (a dot product in four partial sums) and adds M_rc p_r to q_c below it. */
static void symv(const mjtNum* restrict M, int n, const mjtNum* restrict p, mjtNum* restrict q) {
  for (int r = 0; r < n; r++) q[r] = 0;
  for (int r = 0; r < n; r++) {
    const mjtNum* restrict Mr = M + (size_t)r * n;
    const mjtNum pr = p[r];
    mjtNum s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    int c = 0;
    for (; c + 4 <= r; c += 4) {
      s0 += Mr[c] * p[c];
      s1 += Mr[c + 1] * p[c + 1];
      s2 += Mr[c + 2] * p[c + 2];
      s3 += Mr[c + 3] * p[c + 3];
      q[c] += Mr[c] * pr;
      q[c + 1] += Mr[c + 1] * pr;
      q[c + 2] += Mr[c + 2] * pr;
      q[c + 3] += Mr[c + 3] * pr;
    }
    for (; c < r; c++) {
      s0 += Mr[c] * p[c];
      q[c] += Mr[c] * pr;
    }
    q[r] += ((s0 + s1) + (s2 + s3)) + Mr[r] * pr;
  }
}

/* z = P^-1 r from P = L D L^T (h->L, h->Pinvd): both triangular solves by rows of L, so that
 * every pass reads L in storage order; single-precision entries, double arithmetic. */
static void factor_solve(const float* restrict L, const mjtNum* restrict invd, int n,
                         const mjtNum* restrict r, mjtNum* restrict z) {
  for (int k = 0; k < n; k++) {
    const float* restrict Lk = L + (size_t)k * (k - 1) / 2;
    mjtNum s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    int c = 0;
    for (; c + 4 <= k; c += 4) {
      s0 += Lk[c] * z[c];
      s1 += Lk[c + 1] * z[c + 1];
      s2 += Lk[c + 2] * z[c + 2];
      s3 += Lk[c + 3] * z[c + 3];
    }
    for (; c < k; c++) s0 += Lk[c] * z[c];
    z[k] = r[k] - ((s0 + s1) + (s2 + s3));
  }
  for (int k = 0; k < n; k++) z[k] *= invd[k];
  for (int k = n - 1; k > 0; k--) {  /* L^T z = .: z_k final, then out of the rows above */
    const float* restrict Lk = L + (size_t)k * (k - 1) / 2;
    const mjtNum zk = z[k];
    for (int c = 0; c < k; c++) z[c] -= Lk[c] * zk;
  }
}

/* Factorise M at the centres x: its factor in h->M (double, the step's exact solve when x is
 * the step's own) and, rounded, in h->L; the row whose pivot fails, or -1. */
static int factor_at(Hydro* h, const mjtNum* x, mjtNum* pivot) {
  const int n3 = 3 * h->n;
  hydro_mobility(h, x, h->M, h->w);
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
 * reference relative to the spheres' mean displacement (a translation leaves M as it is), or
 * where cg does not converge in MJSWIM_CG_MAX_ITERATIONS (or meets p^T M p <= 0, which M
 * positive definite excludes): that factorisation is the definiteness check.  P itself
 * is a cache in plugin_data, recomputed from x_ref when it is another's (a state set from
 * another run), so that the force is a function of the state alone.  Returns -1, or the row of
 * M whose pivot failed (its value in *pivot). */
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
      hydro_mobility(h, x, h->M, h->w);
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
