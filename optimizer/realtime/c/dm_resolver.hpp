// A header-only C++ class over the exported resolver's C API.
#ifndef DM_RESOLVER_HPP
#define DM_RESOLVER_HPP

#include "dm_problem.h"

namespace dynmanip {

// One controller's resolver. It holds every buffer (sizeof(Resolver) bytes): construct it
// before the control loop; step() allocates nothing and throws nothing.
class Resolver {
 public:
  static constexpr int nq = DM_NQ;
  static constexpr int nv = DM_NV;
  static constexpr int n_target = DM_NT;

  Resolver() noexcept : status_(dm_resolver_init(&state_)) {}
  Resolver(const Resolver &) = delete;
  Resolver &operator=(const Resolver &) = delete;

  // The status of construction: 0, or a negative dm_status.
  int status() const noexcept { return status_; }

  // One tick toward target from measured_q (nullptr: from the last tick); out_q gets nq numbers.
  int step(const double *target, const double *measured_q, double *out_q) noexcept {
    return dm_resolver_step(&state_, target, measured_q, out_q);
  }

  int reset(const double *q = nullptr) noexcept { return dm_resolver_reset(&state_, q); }
  int set_direction(const double *direction) noexcept {
    return dm_resolver_set_direction(&state_, direction);
  }
  int set_step_bound(const double *bound) noexcept {
    return dm_resolver_set_step_bound(&state_, bound);
  }

  // The metric at the configuration the last tick started from, where defined.
  bool value(double &out) const noexcept { return dm_resolver_value(&state_, &out) != 0; }
  double task_error() const noexcept { return dm_resolver_task_error(&state_); }
  const double *q() const noexcept { return dm_resolver_q(&state_); }

 private:
  dm_resolver state_;
  int status_;
};

}  // namespace dynmanip

#endif
