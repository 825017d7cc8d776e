// The exported resolver in a fixed-rate 1 kHz loop: the target moves on a circle (5 cm) around
// the problem's own, each tick is timed, and the tick times are summarised at the end.
//   ./dm_example [ticks=5000]
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "dm_resolver.hpp"

namespace {

constexpr long kPeriodNs = 1000000;  // 1 kHz

double elapsed_us(const timespec &a, const timespec &b) {
  return (b.tv_sec - a.tv_sec) * 1e6 + (b.tv_nsec - a.tv_nsec) * 1e-3;
}

void advance(timespec &t, long ns) {
  t.tv_nsec += ns;
  while (t.tv_nsec >= 1000000000L) {
    t.tv_nsec -= 1000000000L;
    t.tv_sec += 1;
  }
}

}  // namespace

int main(int argc, char **argv) {
  const long ticks = argc > 1 ? std::atol(argv[1]) : 5000;
  if (ticks <= 0) {
    std::fprintf(stderr, "usage: %s [ticks > 0]\n", argv[0]);
    return 2;
  }
  // A real-time loop's usual set-up, where the process may: its memory locked (no page faults in
  // a tick) and a FIFO priority. Without the privileges it runs on, and says so.
  const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  sched_param priority{};
  priority.sched_priority = 80;
  const bool fifo = sched_setscheduler(0, SCHED_FIFO, &priority) == 0;
  auto resolver = std::make_unique<dynmanip::Resolver>();  // every buffer, before the loop
  if (resolver->status() != 0) {
    std::fprintf(stderr, "dm_resolver_init failed: status %d\n", resolver->status());
    return 1;
  }
  std::vector<double> times(ticks), target(DM_LEN(DM_NT)), q(DM_NQ);
  long counts[3] = {0, 0, 0}, missed = 0;
  std::printf("%s: %s at %s, nq %d, nv %d; %ld ticks at 1 kHz (memory %s, %s scheduling)\n",
              DM_ROBOT, DM_OBJECTIVE, DM_POINT, DM_NQ, DM_NV, ticks,
              locked ? "locked" : "not locked", fifo ? "FIFO" : "default");
  timespec next;
  clock_gettime(CLOCK_MONOTONIC, &next);
  for (long k = 0; k < ticks; ++k) {
    const double phase = 2.0 * M_PI * k / 4000.0;  // one turn in 4 s
    for (int i = 0; i < DM_NT; ++i)
      target[i] = DM_TARGET[i] + 0.05 * (i % 3 == 0 ? std::cos(phase) - 1.0
                                         : i % 3 == 1 ? std::sin(phase) : 0.0);
    timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    const int status = resolver->step(target.data(), nullptr, q.data());
    clock_gettime(CLOCK_MONOTONIC, &b);
    times[k] = elapsed_us(a, b);
    if (status < 0 || status > 2) {
      std::fprintf(stderr, "tick %ld: status %d\n", k, status);
      return 1;
    }
    counts[status] += 1;
    advance(next, kPeriodNs);
    timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (elapsed_us(next, now) > 0) missed += 1;
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
  }
  std::vector<double> sorted(times);
  std::sort(sorted.begin(), sorted.end());
  auto at = [&](double p) { return sorted[std::min<long>(ticks - 1, (long)(p * ticks))]; };
  double value = 0;
  const bool has = resolver->value(value);
  std::printf("tick time (us): median %.2f  p99 %.2f  p99.9 %.2f  max %.2f\n", at(0.5), at(0.99),
              at(0.999), sorted.back());
  std::printf("status: sqp %ld  relaxed %ld  failed %ld;  deadlines missed %ld\n", counts[0],
              counts[1], counts[2], missed);
  std::printf("last: task error %.3g, %s %s\n", resolver->task_error(), DM_OBJECTIVE,
              has ? std::to_string(value).c_str() : "undefined");
  std::printf("histogram (us):\n");
  const double edges[] = {0, 5, 10, 15, 20, 30, 50, 100, 250, 500, 1000, INFINITY};
  for (int b = 0; b + 1 < (int)(sizeof edges / sizeof *edges); ++b) {
    long n = std::count_if(times.begin(), times.end(),
                           [&](double t) { return t >= edges[b] && t < edges[b + 1]; });
    if (n) std::printf("  [%6.0f, %6.0f)  %8ld\n", edges[b], edges[b + 1], n);
  }
  return 0;
}
