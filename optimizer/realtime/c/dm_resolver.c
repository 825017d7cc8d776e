/* The resolver's tick around the generated functions (dm_tick, dm_clip, dm_bfgs): the halvings
 * that keep held contacts, the QP's retry after a failure, the clip onto the limits, the BFGS
 * update and the trust region of relaxed ticks. The Python library's Resolver runs this file. */
#include <math.h>
#include <string.h>

#include "dm_resolver.h"

#define DM_MAGIC 0x646d7265736f6c76UL

/* The generated functions (CasADi's calling convention). */
int dm_tick(const double **arg, double **res, long long *iw, double *w, int mem);
int dm_clip(const double **arg, double **res, long long *iw, double *w, int mem);
int dm_bfgs(const double **arg, double **res, long long *iw, double *w, int mem);
#if DM_HAS_START
int dm_start(const double **arg, double **res, long long *iw, double *w, int mem);
#endif
#if DM_HAS_VALUE
int dm_value(const double **arg, double **res, long long *iw, double *w, int mem);
#endif
void dm_arena_enter(dm_arena *arena);
void dm_arena_leave(void);

/* Where the tick's outputs lie in r->out. */
enum {
  O_POINT = 0,
  O_DELTA = DM_NQ + DM_NW,
  O_LAM = O_DELTA + DM_N,
  O_GRAD_PREV = O_LAM + DM_NLAM,
  O_GRAD = O_GRAD_PREV + DM_N,
  O_F = O_GRAD + DM_N,
  O_TASK, O_SLACK, O_HELD_BEFORE, O_HELD_AFTER, O_TASK_ERROR,
  O_SCREENED
};

typedef char dm_out_size_check[(O_SCREENED + DM_NSCREENED == DM_NOUT) ? 1 : -1];

static int ready(const dm_resolver *r) { return r != 0 && r->magic == DM_MAGIC; }

static int finite_within(const double *x, int n, double bound) {
  for (int i = 0; i < n; ++i)
    if (!(fabs(x[i]) <= bound)) return 0; /* false for NaN and inf */
  return 1;
}

static int valid_q(const double *q) {
  if (!finite_within(q, DM_NQ, DM_MAX_MAGNITUDE)) return 0;
  for (int b = 0; b < DM_N_UNITS; ++b) {
    double norm = 0;
    for (int i = 0; i < DM_UNIT_SIZE[b]; ++i) norm += q[DM_UNIT_START[b] + i] * q[DM_UNIT_START[b] + i];
    if (!(fabs(sqrt(norm) - 1.0) <= DM_UNIT_TOLERANCE)) return 0;
  }
  return 1;
}

/* The objective's own variables for the current q: generated (dm_start) or the caller's. */
static int start_w(dm_resolver *r) {
  if (DM_NW == 0) return 0;
#if DM_HAS_START
  r->arg[0] = r->q;
  r->res[0] = r->q + DM_NQ;
  return dm_start(r->arg, r->res, r->iw, r->w, 0) ? DM_NO_START : 0;
#else
  if (r->start == 0) return DM_NO_START;
  return r->start(r->start_context, r->q, r->q + DM_NQ) ? DM_NO_START : 0;
#endif
}

/* The metric of the last tick: at the q it reached from its screened numbers (dm_value), else
 * from what it minimised at the q it started from. */
static double metric(dm_resolver *r, double f) {
#if DM_HAS_VALUE
  double value = NAN;
  (void)f;
  r->arg[0] = r->screened;
  r->res[0] = &value;
  if (dm_value(r->arg, r->res, r->iw, r->w, 0) != 0) return NAN;
  return value;
#else
  return DM_LOGARITHMIC ? exp(-f) : -f;
#endif
}

/* Forget the curvature and the relaxed ticks' history; the objective's variables anew from q. */
static int forget(dm_resolver *r) {
  memset(r->H, 0, sizeof r->H);
  for (int i = 0; i < DM_N; ++i) r->H[i * DM_N + i] = DM_CURVATURE[i];
  memset(r->s, 0, sizeof r->s);
  memset(r->grad, 0, sizeof r->grad);
  memset(r->lam, 0, DM_NLAM * sizeof(double));
  r->has_grad = 0;
  r->scale = 1.0;
  r->has_merit = 0;
  return start_w(r);
}

size_t dm_resolver_size(void) { return sizeof(dm_resolver); }

int dm_resolver_set_direction(dm_resolver *r, const double *direction) {
  if (direction == 0) return DM_BAD_POINTER;
  if (!ready(r)) return DM_BAD_STATE;
  if (!finite_within(direction, DM_NU, DM_MAX_MAGNITUDE)) return DM_BAD_DIRECTION;
  double norm = 0;
  for (int i = 0; i < DM_NU; ++i) norm += direction[i] * direction[i];
  norm = sqrt(norm);
  if (!DM_DIRECTED) { /* an objective of no direction: the numbers are not read */
    memcpy(r->u, direction, sizeof r->u);
    return 0;
  }
  if (!(norm > 1e-12)) return DM_BAD_DIRECTION;
  for (int i = 0; i < DM_NU; ++i) r->u[i] = direction[i] / norm;
  return 0;
}

int dm_resolver_set_step_bound(dm_resolver *r, const double *bound) {
  if (bound == 0) return DM_BAD_POINTER;
  if (!ready(r)) return DM_BAD_STATE;
  for (int i = 0; i < DM_NV; ++i)
    if (!(bound[i] > 0 && bound[i] <= DM_MAX_MAGNITUDE)) return DM_BAD_STEP;
  memcpy(r->step, bound, sizeof r->step);
  return 0;
}

int dm_resolver_set_start(dm_resolver *r, dm_start_fn start, void *context) {
  if (!ready(r)) return DM_BAD_STATE;
  r->start = start;
  r->start_context = context;
  return 0;
}

int dm_resolver_start(dm_resolver *r, size_t size, const double *q0, const double *target,
                      const double *direction, const double *step_bound) {
  if (r == 0 || q0 == 0 || target == 0 || direction == 0 || step_bound == 0) return DM_BAD_POINTER;
  if (size < sizeof(dm_resolver)) return DM_BAD_STATE;
  if (!valid_q(q0)) return DM_BAD_Q;
  if (!finite_within(target, DM_NT, DM_MAX_MAGNITUDE)) return DM_BAD_TARGET;
  memset(r, 0, sizeof(dm_resolver));
  r->magic = DM_MAGIC;
  int status = dm_resolver_set_direction(r, direction);
  if (status == 0) status = dm_resolver_set_step_bound(r, step_bound);
  if (status != 0) {
    r->magic = 0;
    return status;
  }
  memcpy(r->q, q0, DM_NQ * sizeof(double));
  memcpy(r->target, target, DM_NT * sizeof(double));
  r->arena.base = (unsigned char *)r->arena_bytes;
  r->arena.size = sizeof r->arena_bytes;
  r->status = DM_SQP;
  r->task_error = -1;
  forget(r); /* without a start function yet, the objective's variables stay 0 */
  return 0;
}

int dm_resolver_reset(dm_resolver *r, const double *q) {
  if (!ready(r)) return DM_BAD_STATE;
  if (q != 0) {
    if (!valid_q(q)) return DM_BAD_Q;
    memcpy(r->q, q, DM_NQ * sizeof(double));
  }
  return forget(r);
}

/* The generated tick from the current state with the step bound r->bound; a failed QP forgets the
 * curvature and tries once more. 0, or -1 when it failed twice. */
static int run(dm_resolver *r, const double *target) {
  for (int attempt = 0; attempt < 2; ++attempt) {
    const double *in[6] = {r->q, r->u, target, r->H, r->lam, r->bound};
    double *out[12] = {r->out + O_POINT, r->out + O_DELTA, r->out + O_LAM, r->out + O_GRAD_PREV,
                       r->out + O_GRAD, r->out + O_F, r->out + O_TASK, r->out + O_SLACK,
                       r->out + O_HELD_BEFORE, r->out + O_HELD_AFTER, r->out + O_TASK_ERROR,
                       r->out + O_SCREENED};
    for (int i = 0; i < 6; ++i) r->arg[i] = in[i];
    for (int i = 0; i < 11 + (DM_NSCREENED > 0); ++i) r->res[i] = out[i];
    r->arena.overflow = 0;
    int failed = dm_tick(r->arg, r->res, r->iw, r->w, 0) != 0 || r->arena.overflow;
    if (!failed) return 0;
    if (attempt == 0 && forget(r) != 0) return -1;
  }
  return -1;
}

/* A tick whose held contacts stay within DM_HELD, or halve their error from a state off them:
 * the step bound halved up to DM_HALVINGS times. 0, or -1 (hold still). */
static int held_tick(dm_resolver *r, const double *target) {
  for (int i = 0; i < DM_NV; ++i) r->bound[i] = r->step[i] * r->scale;
  for (int k = 0; k <= DM_HALVINGS; ++k) {
    if (run(r, target) != 0) return -1;
    double before = r->out[O_HELD_BEFORE], after = r->out[O_HELD_AFTER];
    if (after <= DM_HELD || after <= 0.5 * before) return 0;
    for (int i = 0; i < DM_NV; ++i) r->bound[i] *= 0.5;
  }
  return -1;
}

/* The clip onto the limits (the QP meets its bounds to ~1e-12), then the BFGS update on the step
 * that led here, then the new state. */
static void commit(dm_resolver *r) {
  const double *clip_in[4] = {r->q, r->out + O_POINT, r->out + O_DELTA, r->bound};
  for (int i = 0; i < 4; ++i) r->arg[i] = clip_in[i];
  r->res[0] = r->clip_q;
  r->res[1] = r->y;
  dm_clip(r->arg, r->res, r->iw, r->w, 0); /* arithmetic only: cannot fail */
  memcpy(r->out + O_POINT, r->clip_q, sizeof r->clip_q);
  memcpy(r->out + O_DELTA, r->y, DM_NV * sizeof(double));
  if (r->has_grad) {
    for (int i = 0; i < DM_N; ++i) r->y[i] = r->out[O_GRAD_PREV + i] - r->grad[i];
    const double *bfgs_in[3] = {r->H, r->s, r->y};
    for (int i = 0; i < 3; ++i) r->arg[i] = bfgs_in[i];
    r->res[0] = r->H_next;
    dm_bfgs(r->arg, r->res, r->iw, r->w, 0);
    memcpy(r->H, r->H_next, sizeof r->H);
  }
  memcpy(r->q, r->out + O_POINT, sizeof r->q);
  memcpy(r->s, r->out + O_DELTA, sizeof r->s);
  memcpy(r->lam, r->out + O_LAM, DM_NLAM * sizeof(double));
  memcpy(r->grad, r->out + O_GRAD, sizeof r->grad);
  r->has_grad = 1;
}

/* The trust region of relaxed ticks toward one target: where the l1 merit did not fall, it
 * halves (down to DM_MIN_SCALE); a tick that meets the task, a new target or direction, and a
 * merit that is not finite start again from the whole bound. */
static void adapt(dm_resolver *r, const double *target, double merit) {
  if (r->status != DM_RELAXED || !isfinite(merit)) {
    r->scale = 1.0;
    r->has_merit = 0;
    return;
  }
  int same = r->has_merit && memcmp(r->merit_target, target, DM_NT * sizeof(double)) == 0 &&
             memcmp(r->merit_u, r->u, sizeof r->merit_u) == 0;
  if (same) {
    if (merit >= r->merit - 1e-12 * fabs(r->merit)) r->scale = fmax(DM_MIN_SCALE, 0.5 * r->scale);
  } else {
    r->scale = 1.0;
  }
  r->has_merit = 1;
  r->merit = merit;
  memcpy(r->merit_target, target, DM_NT * sizeof(double));
  memcpy(r->merit_u, r->u, sizeof r->merit_u);
}

static int hold(dm_resolver *r, double *out_q, int status) {
  if (out_q != 0 && ready(r)) memcpy(out_q, r->q, DM_NQ * sizeof(double));
  return status;
}

int dm_resolver_step(dm_resolver *r, const double *target, const double *measured_q,
                     double *out_q) {
  if (r == 0 || target == 0 || out_q == 0) return hold(r, out_q, DM_BAD_POINTER);
  if (!ready(r)) return DM_BAD_STATE;
  if (!finite_within(target, DM_NT, DM_MAX_MAGNITUDE)) return hold(r, out_q, DM_BAD_TARGET);
  if (measured_q != 0 && !valid_q(measured_q)) return hold(r, out_q, DM_BAD_Q);
  if (measured_q != 0) {
    int moved = 0;
    for (int i = 0; i < DM_NQ; ++i) moved |= measured_q[i] != r->q[i];
    memcpy(r->q, measured_q, DM_NQ * sizeof(double));
    if (moved && start_w(r) != 0) return hold(r, out_q, DM_NO_START);
  }
  r->arena.base = (unsigned char *)r->arena_bytes; /* a copied resolver uses its own */
  r->arena.size = sizeof r->arena_bytes;
  dm_arena_enter(&r->arena);
  int held = held_tick(r, target);
  dm_arena_leave();
  if (held != 0) {
    r->status = DM_FAILED;
    r->has_value = 0;
    r->task_error = -1;
    return hold(r, out_q, DM_FAILED);
  }
  memcpy(r->screened, r->out + O_SCREENED, DM_NSCREENED * sizeof(double));
  commit(r);
  double f = r->out[O_F], task = r->out[O_TASK], slack = r->out[O_SLACK];
  double value = metric(r, f);
  r->f = f;
  r->has_value = (DM_HAS_VALUE || isfinite(f)) && isfinite(value);
  r->value = r->has_value ? value : 0.0;
  r->task_error = r->out[O_TASK_ERROR];
  r->status = slack <= 1e-9 * fmax(1.0, task) ? DM_SQP : DM_RELAXED;
  adapt(r, target, f + DM_PENALTY * task);
  memcpy(out_q, r->q, DM_NQ * sizeof(double));
  return r->status;
}

int dm_resolver_value(const dm_resolver *r, double *value) {
  if (!ready(r) || value == 0 || !r->has_value) return 0;
  *value = r->value;
  return 1;
}

double dm_resolver_task_error(const dm_resolver *r) { return ready(r) ? r->task_error : -1.0; }

const double *dm_resolver_q(const dm_resolver *r) { return ready(r) ? r->q : 0; }

const double *dm_resolver_screened(const dm_resolver *r) { return ready(r) ? r->screened : 0; }
