/* dynmanip's real-time resolver: one SQP step of a dynamic-manipulability problem per control tick.
 *
 * The caller owns every byte: a dm_resolver is a plain struct (sizeof(dm_resolver) bytes, static,
 * on the stack or allocated once). dm_resolver_step allocates nothing, takes no lock and shares no
 * mutable state with another resolver: one resolver per control loop, any number of them in any
 * number of threads.
 *
 * The robot, the problem and its sizes come from dm_config.h, written by `dynmanip export
 * resolver` (or by the Python library for its own resolver: both run this file).
 */
#ifndef DM_RESOLVER_H
#define DM_RESOLVER_H

#include <stddef.h>

#include "dm_config.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What a call returned. Non-negative: a tick was taken (or held still); negative: bad input, the
 * resolver and out_q's configuration unchanged. They mirror the Python Tick.status. */
enum dm_status {
  DM_SQP = 0,          /* the task met, the metric ascended in its null space ("sqp") */
  DM_RELAXED = 1,      /* the linearised task out of reach: moved as close as allowed ("relaxed") */
  DM_FAILED = 2,       /* the QP failed twice, or no step kept the held contacts: q unchanged */
  DM_BAD_POINTER = -1, /* a NULL pointer where one is required */
  DM_BAD_STATE = -2,   /* the resolver was not initialised by dm_resolver_init (or is corrupt) */
  DM_BAD_Q = -3,       /* a measured q not finite, beyond DM_MAX_MAGNITUDE, or a non-unit block */
  DM_BAD_TARGET = -4,  /* a target not finite or beyond DM_MAX_MAGNITUDE */
  DM_BAD_DIRECTION = -5, /* a direction not finite, or of zero length (a directed objective) */
  DM_NO_START = -6,    /* the objective has variables of its own and no start function was set */
  DM_BAD_STEP = -7     /* a step bound not finite and positive */
};

/* The objective's own variables for a configuration (objectives with DM_NW > 0). */
typedef int (*dm_start_fn)(void *context, const double *q, double *w);

/* The arena the QP solver allocates from during a tick (its malloc, renamed): part of the
 * resolver, so a tick allocates nothing. */
typedef struct dm_arena {
  unsigned char *base;
  size_t size, used, peak;
  long live;
  int overflow;
} dm_arena;

/* An array's length: at least 1 (C has no empty arrays); the code uses the sizes themselves. */
#define DM_LEN(n) ((n) > 0 ? (n) : 1)

typedef struct dm_resolver {
  unsigned long magic;
  double q[DM_NQ + DM_NW];          /* the configuration, then the objective's own variables */
  double H[DM_N * DM_N];            /* the damped BFGS approximation of the Lagrangian's Hessian */
  double s[DM_N], grad[DM_N];       /* the last step and the Lagrangian's gradient after it */
  double lam[DM_LEN(DM_NLAM)];              /* the last multipliers */
  int has_grad;
  double step[DM_NV];               /* the step bound: min(trust region, v_max dt) a coordinate */
  double scale;                     /* the relaxed ticks' trust region, a fraction of step */
  int has_merit;
  double merit, merit_target[DM_LEN(DM_NT)], merit_u[DM_NU];
  double u[DM_NU];                  /* the direction (unit) */
  double target[DM_LEN(DM_NT)];             /* the default target */
  dm_start_fn start;
  void *start_context;
  /* the last tick */
  int status, has_value;
  double value, task_error, f;
  double screened[DM_LEN(DM_NSCREENED)];
  /* the tick's buffers */
  double bound[DM_NV], y[DM_N], clip_q[DM_NQ], H_next[DM_N * DM_N];
  double out[DM_NOUT];
  const double *arg[DM_SZ_ARG];
  double *res[DM_SZ_RES];
  long long iw[DM_SZ_IW];
  double w[DM_SZ_W];
  dm_arena arena;
  double arena_bytes[DM_ARENA_BYTES / sizeof(double)];
} dm_resolver;

/* sizeof(dm_resolver): the one buffer a resolver needs. */
size_t dm_resolver_size(void);

/* Start a resolver at q0 (DM_NQ numbers), toward target (DM_NT) along direction (DM_NU) with the
 * per-coordinate step bound (DM_NV). size: the bytes of *r. An exported problem's
 * dm_resolver_init (dm_problem.h) calls it with the problem's own. */
int dm_resolver_start(dm_resolver *r, size_t size, const double *q0, const double *target,
                      const double *direction, const double *step_bound);

/* Forget the curvature; start the next tick from q (NULL: the last tick's configuration). */
int dm_resolver_reset(dm_resolver *r, const double *q);

/* One tick toward target (DM_NT numbers) from measured_q (DM_NQ numbers; NULL: from the last
 * tick's result). Writes the next configuration to out_q (DM_NQ numbers) and returns a status;
 * on a negative status or DM_FAILED, out_q is the configuration the tick started from. */
int dm_resolver_step(dm_resolver *r, const double *target, const double *measured_q,
                     double *out_q);

/* The direction the metric is maximised along (DM_NU numbers; normalised). */
int dm_resolver_set_direction(dm_resolver *r, const double *direction);

/* The per-coordinate step bound (DM_NV positive numbers). */
int dm_resolver_set_step_bound(dm_resolver *r, const double *bound);

/* The start function of an objective with variables of its own. */
int dm_resolver_set_start(dm_resolver *r, dm_start_fn start, void *context);

/* The last tick's metric: 1 and *value where defined, 0 where not (a singular configuration; a
 * failed tick). At the configuration the tick started from; for an objective with variables of
 * its own (DM_HAS_VALUE: the spectral indices), its exact value at the one it reached. */
int dm_resolver_value(const dm_resolver *r, double *value);

/* The largest task residual at the configuration the last tick started from (-1: none). */
double dm_resolver_task_error(const dm_resolver *r);

/* The configuration (DM_NQ numbers) the next tick starts from. */
const double *dm_resolver_q(const dm_resolver *r);

/* What the last tick's objective certifies itself by, at the configuration it reached
 * (DM_NSCREENED numbers: the capability's LP data; none for the ellipsoid's kinds). */
const double *dm_resolver_screened(const dm_resolver *r);

#ifdef __cplusplus
}
#endif

#endif
