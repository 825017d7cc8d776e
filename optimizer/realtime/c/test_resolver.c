/* The exported resolver's C tests.
 *   dm_test              bad input, an uninitialised resolver, two resolvers in two threads,
 *                        the arena's peak use
 *   dm_test allocations  no allocation in 10 000 ticks (under LD_PRELOAD=libdm_count_alloc.so)
 * Each check prints what it measured; the exit status is the number of failed checks. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dm_problem.h"

#define TICKS 400

static int failures;

static void check(int ok, const char *what) {
  printf("%s: %s\n", ok ? "ok" : "FAILED", what);
  if (!ok) failures += 1;
}

/* The target of tick k of run `which`: the problem's own, moved on a circle (2 cm a run). */
static void target_at(int which, long k, double *target) {
  double phase = 2.0 * M_PI * k / 1000.0;
  for (int i = 0; i < DM_NT; ++i)
    target[i] = DM_TARGET[i] + 0.02 * (which + 1) *
                (i % 3 == 0 ? cos(phase) - 1.0 : i % 3 == 1 ? sin(phase) : 0.0);
}

typedef struct {
  int which;
  dm_resolver *r;
  double q[TICKS][DM_NQ];
  int status[TICKS];
} run_t;

static void *run(void *argument) {
  run_t *t = (run_t *)argument;
  double target[DM_LEN(DM_NT)];
  dm_resolver_init(t->r);
  for (long k = 0; k < TICKS; ++k) {
    target_at(t->which, k, target);
    t->status[k] = dm_resolver_step(t->r, target, NULL, t->q[k]);
  }
  return NULL;
}

static void bad_input(void) {
  dm_resolver *r = malloc(sizeof *r);
  double target[DM_LEN(DM_NT)], q[DM_NQ], out[DM_NQ], before[DM_NQ];
  check(dm_resolver_init(r) == 0, "init at the reference configuration");
  target_at(0, 0, target);
  for (int k = 0; k < 5; ++k) dm_resolver_step(r, target, NULL, out);
  memcpy(before, dm_resolver_q(r), sizeof before);
  dm_resolver *copy = malloc(sizeof *copy);
  memcpy(copy, r, sizeof *r);
  check(dm_resolver_step(NULL, target, NULL, out) == DM_BAD_POINTER, "a NULL resolver");
  check(dm_resolver_step(r, NULL, NULL, out) == DM_BAD_POINTER &&
            memcmp(out, before, sizeof out) == 0, "a NULL target: q unchanged in out_q");
  check(dm_resolver_step(r, target, NULL, NULL) == DM_BAD_POINTER, "a NULL out_q");
  if (DM_NT > 0) {
    double bad[DM_LEN(DM_NT)];
    memcpy(bad, target, sizeof bad);
    bad[0] = NAN;
    memset(out, 0, sizeof out);
    check(dm_resolver_step(r, bad, NULL, out) == DM_BAD_TARGET && memcmp(out, before, sizeof out) == 0,
          "a NaN target: status, q unchanged");
    bad[0] = INFINITY;
    check(dm_resolver_step(r, bad, NULL, out) == DM_BAD_TARGET, "an infinite target");
  }
  memcpy(q, before, sizeof q);
  q[DM_NQ - 1] = NAN;
  memset(out, 0, sizeof out);
  check(dm_resolver_step(r, target, q, out) == DM_BAD_Q && memcmp(out, before, sizeof out) == 0,
        "a NaN measured q: status, q unchanged");
  q[DM_NQ - 1] = 1e7;
  check(dm_resolver_step(r, target, q, out) == DM_BAD_Q, "a measured q beyond 1e6");
  if (DM_N_UNITS > 0) {
    memcpy(q, before, sizeof q);
    q[DM_UNIT_START[0]] *= 1.5;
    check(dm_resolver_step(r, target, q, out) == DM_BAD_Q, "a measured quaternion of norm != 1");
  }
  check(dm_resolver_reset(r, q) == DM_BAD_Q, "a bad q to reset");
  double zero[DM_NU];
  memset(zero, 0, sizeof zero);
  check(!DM_DIRECTED || dm_resolver_set_direction(r, zero) == DM_BAD_DIRECTION,
        "a zero direction");
  double step[DM_NV];
  memcpy(step, DM_STEP_BOUND, sizeof step);
  step[0] = -1;
  check(dm_resolver_set_step_bound(r, step) == DM_BAD_STEP, "a negative step bound");
  check(memcmp(r, copy, sizeof *r) == 0, "after every refusal, the resolver is byte for byte as before");
  double a[DM_NQ], b[DM_NQ];
  check(dm_resolver_step(r, target, NULL, a) >= 0 && dm_resolver_step(copy, target, NULL, b) >= 0 &&
            memcmp(a, b, sizeof a) == 0, "and its next tick is the untouched copy's");
  dm_resolver blank;
  memset(&blank, 0, sizeof blank);
  check(dm_resolver_step(&blank, target, NULL, out) == DM_BAD_STATE, "an uninitialised resolver");
  check(dm_resolver_start(r, sizeof *r - 1, DM_Q_REFERENCE, DM_TARGET, DM_DIRECTION,
                          DM_STEP_BOUND) == DM_BAD_STATE, "a buffer too small");
  printf("arena: peak %zu of %zu bytes\n", copy->arena.peak, copy->arena.size);
  check(copy->arena.peak > 0 && copy->arena.peak <= copy->arena.size / 2,
        "the QP's workspace takes at most half of the arena");
  free(r);
  free(copy);
}

static void threads(void) {
  run_t *serial = calloc(2, sizeof *serial), *parallel = calloc(2, sizeof *parallel);
  pthread_t thread[2];
  for (int i = 0; i < 2; ++i) {
    serial[i].which = parallel[i].which = i;
    serial[i].r = malloc(sizeof(dm_resolver));
    parallel[i].r = malloc(sizeof(dm_resolver));
    run(&serial[i]);
  }
  for (int i = 0; i < 2; ++i) pthread_create(&thread[i], NULL, run, &parallel[i]);
  for (int i = 0; i < 2; ++i) pthread_join(thread[i], NULL);
  int same = 1, moved = 0, ran = 1;
  for (int i = 0; i < 2; ++i) {
    same &= memcmp(serial[i].q, parallel[i].q, sizeof serial[i].q) == 0;
    same &= memcmp(serial[i].status, parallel[i].status, sizeof serial[i].status) == 0;
    for (int k = 0; k < TICKS; ++k) ran &= serial[i].status[k] >= 0 && serial[i].status[k] < 2;
  }
  moved = memcmp(serial[0].q[TICKS - 1], serial[1].q[TICKS - 1], sizeof serial[0].q[0]) != 0;
  check(ran, "two resolvers tick (sqp or relaxed) toward their own targets");
  check(moved, "the two runs differ (their targets do)");
  check(same, "two resolvers in two threads give each one's serial answers, bit for bit");
  for (int i = 0; i < 2; ++i) {
    free(serial[i].r);
    free(parallel[i].r);
  }
  free(serial);
  free(parallel);
}

static int allocations(void) {
  void (*start)(void) = (void (*)(void))dlsym(RTLD_DEFAULT, "dm_count_alloc_start");
  long (*stop)(void) = (long (*)(void))dlsym(RTLD_DEFAULT, "dm_count_alloc_stop");
  if (!start || !stop) {
    printf("FAILED: no interposed allocator (run under LD_PRELOAD=libdm_count_alloc.so)\n");
    return 1;
  }
  static dm_resolver r;
  double target[DM_LEN(DM_NT)], q[DM_NQ];
  dm_resolver_init(&r);
  void *(*volatile allocate)(size_t) = malloc;
  start();
  void *p = allocate(64);
  long control = stop();
  free(p);
  check(control == 1, "the counter sees an allocation (the control)");
  long statuses[3] = {0, 0, 0};
  start();
  for (long k = 0; k < 10000; ++k) {
    target_at(1, k, target);
    int status = dm_resolver_step(&r, target, k % 1000 == 999 ? q : NULL, q);
    if (status >= 0 && status <= 2) statuses[status] += 1;
  }
  long calls = stop();
  printf("10000 ticks: sqp %ld, relaxed %ld, failed %ld; allocator calls %ld\n", statuses[0],
         statuses[1], statuses[2], calls);
  check(statuses[0] + statuses[1] == 10000, "every tick is taken");
  check(calls == 0, "no allocation or free in 10 000 ticks of dm_resolver_step");
  return failures;
}

int main(int argc, char **argv) {
  if (argc > 1 && strcmp(argv[1], "allocations") == 0) return allocations();
  bad_input();
  threads();
  printf("%d failed\n", failures);
  return failures;
}
