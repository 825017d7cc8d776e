/* Replays ticks from a file and writes what each returned, for the Python tests to compare.
 *   dm_replay IN OUT
 * IN: doubles: the tick count, then per tick the target (DM_NT), a flag (1: a measured q
 * follows) and DM_NQ numbers. OUT: doubles per tick: the status, q (DM_NQ), whether the value is
 * defined, the value, the task error. */
#include <stdio.h>
#include <stdlib.h>

#include "dm_problem.h"

static dm_resolver resolver;

int main(int argc, char **argv) {
  if (argc != 3) return 2;
  FILE *in = fopen(argv[1], "rb"), *out = fopen(argv[2], "wb");
  if (!in || !out) return 2;
  double count;
  if (fread(&count, sizeof count, 1, in) != 1) return 2;
  if (dm_resolver_init(&resolver) != 0) return 1;
  double target[DM_LEN(DM_NT)], flag, measured[DM_NQ], q[DM_NQ];
  for (long k = 0; k < (long)count; ++k) {
    if (fread(target, sizeof(double), DM_NT, in) != DM_NT || fread(&flag, sizeof flag, 1, in) != 1 ||
        fread(measured, sizeof(double), DM_NQ, in) != DM_NQ)
      return 2;
    double row[DM_NQ + 4];
    row[0] = dm_resolver_step(&resolver, target, flag > 0 ? measured : NULL, q);
    for (int i = 0; i < DM_NQ; ++i) row[1 + i] = q[i];
    double value = 0;
    row[DM_NQ + 1] = dm_resolver_value(&resolver, &value);
    row[DM_NQ + 2] = value;
    row[DM_NQ + 3] = dm_resolver_task_error(&resolver);
    fwrite(row, sizeof(double), DM_NQ + 4, out);
  }
  fclose(in);
  return fclose(out) == 0 ? 0 : 1;
}
