/* The QP solver's allocations during a tick, served from the resolver's own arena.
 *
 * DAQP allocates its workspace at every solve and frees all of it before returning. Its archive
 * is linked with malloc and free renamed to dm_daqp_malloc and dm_daqp_free (objcopy
 * --redefine-sym), which take the bytes from the arena of the resolver ticking in this thread:
 * no call reaches the system's allocator, and no memory is shared between two resolvers. */
#include <stddef.h>

#include "dm_resolver.h"

static _Thread_local dm_arena *dm_current; /* the resolver ticking in this thread, if any */

void dm_arena_enter(dm_arena *arena) {
  arena->used = 0;
  arena->live = 0;
  arena->overflow = 0;
  dm_current = arena;
}

void dm_arena_leave(void) { dm_current = 0; }

void *dm_daqp_malloc(size_t n) {
  dm_arena *a = dm_current;
  if (a == 0) return 0;
  n = (n + 15) & ~(size_t)15;
  if (n > a->size - a->used) {
    a->overflow = 1; /* the tick fails and says so; never memory from elsewhere */
    return 0;
  }
  void *p = a->base + a->used;
  a->used += n;
  a->live += 1;
  if (a->used > a->peak) a->peak = a->used;
  return p;
}

void dm_daqp_free(void *p) {
  dm_arena *a = dm_current;
  if (a == 0 || p == 0) return;
  if (--a->live == 0) a->used = 0; /* DAQP frees its whole workspace at the end of a solve */
}
