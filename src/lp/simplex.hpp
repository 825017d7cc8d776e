// A dense bounded-variable primal simplex for the small LPs of the friction polytopes, with a
// duality certificate on the original data.
//
//   max c'x  s.t.  lower <= x <= upper,  A x <= b,  E x = e.
//
// Each row gets a slack (A_i x + s_i = b_i, s_i >= 0; s_i = 0 on an equality) and an artificial
// (phase 1 drives the artificials to zero from x = 0, clipped to the bounds; a nonbasic variable
// may sit between its bounds). The tableau B^-1 [A I S] is kept dense: the LPs here have tens of
// rows and columns, so a pivot is a few hundred flops. A second objective over the same set starts
// from the last optimal basis (it is feasible), so the many support queries of a projection cost
// a few pivots each.
//
// Nothing is taken on trust: a solve is `kSolved` only when x holds every bound and row to
// `feasibility` of the data's size and a dual point y (the simplex multipliers, clipped to
// y >= 0 on the inequalities) bounds the optimum within `gap` of c'x by weak duality:
//
//   c'x <= b'y + e'z + sum_j max(r_j lower_j, r_j upper_j),   r = c - A'y - E'z,
//
// which needs finite bounds on every x_j with r_j != 0. Anything else is a failing flag, and the
// caller answers by another, slower and checked, path.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace lp {

constexpr double kInf = std::numeric_limits<double>::infinity();

enum Flag : int {
  kSolved = 1,
  kInfeasible = -1,
  kUnbounded = -2,
  kIterations = -3,
  kUncertified = -4,
  kSingular = -5,
};

class Simplex {
 public:
  // Row-major A (ra x n) and E (re x n); bounds may be infinite.
  Simplex(int n, const double * lower, const double * upper, int ra, const double * A,
          const double * b, int re, const double * E, const double * e)
      : n_(n), ra_(ra), m_(ra + re), N_(n + 2 * (ra + re)) {
    const std::size_t m = m_, N = N_;
    lower_.assign(lower, lower + n);
    upper_.assign(upper, upper + n);
    rows_.assign(m * n, 0.0);
    rhs_.assign(m, 0.0);
    for (int i = 0; i < ra; ++i) {
      for (int j = 0; j < n; ++j) rows_[i * n + j] = A[i * n + j];
      rhs_[i] = b[i];
    }
    for (int i = 0; i < re; ++i) {
      for (int j = 0; j < n; ++j) rows_[(ra + i) * n + j] = E[i * n + j];
      rhs_[ra + i] = e[i];
    }
    size_ = 1.0;
    for (double v : rhs_) size_ = std::fmax(size_, std::fabs(v));
    // the scaled columns [A I S] (each row by its largest entry) and their right-hand sides
    scale_.assign(m, 1.0);
    K_.assign(m * N, 0.0);
    srhs_.assign(m, 0.0);
    for (std::size_t i = 0; i < m; ++i) {
      double big = 0.0;
      for (int j = 0; j < n; ++j) big = std::fmax(big, std::fabs(rows_[i * n + j]));
      scale_[i] = big > 0.0 ? big : 1.0;
      for (int j = 0; j < n; ++j) K_[i * N + j] = rows_[i * n + j] / scale_[i];
      K_[i * N + n + i] = 1.0;
      srhs_[i] = rhs_[i] / scale_[i];
    }
    lo_.assign(N, 0.0);
    up_.assign(N, kInf);
    for (int j = 0; j < n; ++j) {
      lo_[j] = lower[j];
      up_[j] = upper[j];
    }
    for (std::size_t i = ra; i < m; ++i) up_[n + i] = 0.0;  // an equality's slack is 0
    T_.assign(m * N, 0.0);
    v_.assign(N, 0.0);
    d_.assign(N, 0.0);
    cost_.assign(N, 0.0);
    basis_.assign(m, -1);
    where_.assign(N, -1);
    x_.assign(n, 0.0);
    cols_ = N_;
  }

  // max c'x from the last basis (phase 1 first, on the first call): the flag.
  int maximize(const double * c, double gap, double feasibility = 1e-9) {
    if (!feasible_) {
      const int flag = phase_one(feasibility);
      if (flag != kSolved) return flag;
    }
    double big = 0.0;
    for (int j = 0; j < n_; ++j) big = std::fmax(big, std::fabs(c[j]));
    gamma_ = big > 0.0 ? big : 1.0;
    std::fill(cost_.begin(), cost_.end(), 0.0);
    for (int j = 0; j < n_; ++j) cost_[j] = c[j] / gamma_;
    for (int attempt = 0; attempt < 2; ++attempt) {
      if (attempt || pivots_ > 200) {  // start afresh from B^-1 of the original columns
        if (!refactor()) return kSingular;
      }
      prices();
      const int flag = iterate();
      if (flag != kSolved) return flag;
      if (certify(c, gap, feasibility)) return kSolved;
    }
    return kUncertified;
  }

  const std::vector<double> & x() const { return x_; }

 private:
  int n_, ra_, m_, N_;
  std::vector<double> lower_, upper_, rows_, rhs_;  // the original data (rows: A then E)
  std::vector<double> scale_, K_, srhs_;            // the scaled columns and right-hand sides
  std::vector<double> lo_, up_, T_, v_, d_, cost_, x_;
  std::vector<int> basis_, where_;
  double size_ = 1.0, gamma_ = 1.0;
  bool feasible_ = false;
  int pivots_ = 0;
  int cols_ = 0;  // the columns kept up to date: all in phase 1, then none of the artificials

  double & T(int i, int j) { return T_[static_cast<std::size_t>(i) * N_ + j]; }

  // Where a variable starts: 0 when its bounds allow it, else the nearer bound. A nonbasic
  // variable may sit between its bounds; it then moves either way.
  static double start(double lo, double up) { return std::fmin(std::fmax(0.0, lo), up); }

  // From every x_j at its start: the slacks basic where they can be, artificials elsewhere; then
  // maximise minus the artificials' sum.
  int phase_one(double feasibility) {
    const int n = n_, m = m_;
    cols_ = N_;
    for (int j = 0; j < n; ++j) v_[j] = start(lo_[j], up_[j]);
    bool any = false;
    for (int i = 0; i < m; ++i) {
      double r = srhs_[i];
      for (int j = 0; j < n; ++j) r -= K_[static_cast<std::size_t>(i) * N_ + j] * v_[j];
      const int s = n + i, a = n + m + i;
      const bool slack = i < ra_ && r >= 0.0;
      K_[static_cast<std::size_t>(i) * N_ + a] = r >= 0.0 ? 1.0 : -1.0;
      lo_[a] = 0.0;
      up_[a] = kInf;
      v_[s] = slack ? r : 0.0;
      v_[a] = slack ? 0.0 : std::fabs(r);
      basis_[i] = slack ? s : a;
      any = any || !slack;
    }
    std::fill(where_.begin(), where_.end(), -1);
    for (int i = 0; i < m; ++i) {
      where_[basis_[i]] = i;
      const double p = K_[static_cast<std::size_t>(i) * N_ + basis_[i]];  // +-1
      for (int j = 0; j < N_; ++j) T(i, j) = K_[static_cast<std::size_t>(i) * N_ + j] / p;
    }
    pivots_ = 0;
    if (any) {
      std::fill(cost_.begin(), cost_.end(), 0.0);
      for (int i = 0; i < m; ++i) cost_[n + m + i] = -1.0;
      prices();
      const int flag = iterate();
      if (flag != kSolved) return flag == kUnbounded ? kSingular : flag;
      double rest = 0.0;
      for (int i = 0; i < m; ++i) rest += v_[n + m + i];
      if (rest > feasibility) return kInfeasible;
    }
    bool basic = false;
    for (int i = 0; i < m; ++i) {  // the artificials stay at zero from now on
      up_[n + m + i] = 0.0;
      if (where_[n + m + i] < 0) v_[n + m + i] = 0.0;
      basic = basic || where_[n + m + i] >= 0;
    }
    cols_ = basic ? N_ : n + m;  // with none basic, their columns are never read again
    feasible_ = true;
    return kSolved;
  }

  // The reduced costs d = cost - cost_B' T of the current basis.
  void prices() {
    for (int j = 0; j < cols_; ++j) d_[j] = cost_[j];
    for (int i = 0; i < m_; ++i) {
      const double cb = cost_[basis_[i]];
      if (cb == 0.0) continue;
      for (int j = 0; j < cols_; ++j) d_[j] -= cb * T(i, j);
    }
    for (int i = 0; i < m_; ++i) d_[basis_[i]] = 0.0;
  }

  int iterate() {
    constexpr double kPrice = 1e-11, kPivot = 1e-9, kHarris = 1e-12;
    const int limit = 50 * (n_ + m_) + 200;
    int degenerate = 0;
    for (int it = 0; it < limit; ++it) {
      // pricing: the largest improving reduced cost (Bland's first one after a degenerate run)
      const bool bland = degenerate > 25;
      int q = -1, dir = 0;
      double best = 0.0;
      for (int j = 0; j < cols_; ++j) {
        if (where_[j] >= 0 || up_[j] <= lo_[j]) continue;
        double score = 0.0;
        int s = 0;
        if (d_[j] > kPrice && v_[j] < up_[j]) {
          score = d_[j];
          s = 1;
        } else if (d_[j] < -kPrice && v_[j] > lo_[j]) {
          score = -d_[j];
          s = -1;
        }
        if (s && score > best) {
          best = score;
          q = j;
          dir = s;
          if (bland) break;
        }
      }
      if (q < 0) return kSolved;
      // Harris's ratio test: the longest step within a small infeasibility, then the largest
      // pivot among the rows that bind before it
      const double own = dir > 0 ? up_[q] - v_[q] : v_[q] - lo_[q];  // to its own bound
      double reach = own;
      for (int i = 0; i < m_; ++i) {
        const double a = T(i, q) * dir;
        const int b = basis_[i];
        if (a > kPivot && std::isfinite(lo_[b]))
          reach = std::fmin(reach, (v_[b] - lo_[b] + kHarris) / a);
        else if (a < -kPivot && std::isfinite(up_[b]))
          reach = std::fmin(reach, (up_[b] - v_[b] + kHarris) / -a);
      }
      if (!std::isfinite(reach)) return kUnbounded;
      int r = -1;
      double step = own, size = 0.0;
      for (int i = 0; i < m_; ++i) {
        const double a = T(i, q) * dir;
        const int b = basis_[i];
        double limit_i;
        if (a > kPivot && std::isfinite(lo_[b]))
          limit_i = (v_[b] - lo_[b]) / a;
        else if (a < -kPivot && std::isfinite(up_[b]))
          limit_i = (up_[b] - v_[b]) / -a;
        else
          continue;
        if (limit_i <= reach && std::fabs(a) > size) {
          size = std::fabs(a);
          r = i;
          step = std::fmax(limit_i, 0.0);
        }
      }
      if (r >= 0 && step >= own) r = -1;  // the entering bound comes first
      if (r < 0) step = own;
      for (int i = 0; i < m_; ++i) v_[basis_[i]] -= T(i, q) * dir * step;
      if (r < 0) {  // a bound flip
        v_[q] = dir > 0 ? up_[q] : lo_[q];
      } else {
        v_[q] += dir * step;
        const int leaving = basis_[r];
        v_[leaving] = T(r, q) * dir > 0 ? lo_[leaving] : up_[leaving];
        pivot(r, q);
      }
      degenerate = step <= 1e-14 ? degenerate + 1 : 0;
    }
    return kIterations;
  }

  void pivot(int r, int q) {
    double * R = &T_[static_cast<std::size_t>(r) * N_];
    const double p = R[q];
    for (int j = 0; j < cols_; ++j) R[j] /= p;
    R[q] = 1.0;
    for (int i = 0; i < m_; ++i) {
      if (i == r) continue;
      const double f = T(i, q);
      if (f == 0.0) continue;
      double * Ti = &T_[static_cast<std::size_t>(i) * N_];
      for (int j = 0; j < cols_; ++j) Ti[j] -= f * R[j];
      Ti[q] = 0.0;
    }
    const double f = d_[q];
    for (int j = 0; j < cols_; ++j) d_[j] -= f * R[j];
    d_[q] = 0.0;
    where_[basis_[r]] = -1;
    basis_[r] = q;
    where_[q] = r;
    ++pivots_;
  }

  // The tableau and the basic values afresh: B^-1 [K | rhs - K_N v_N] by Gauss-Jordan with
  // partial pivoting on the basis columns.
  bool refactor() {
    const int m = m_, w = m + N_ + 1;
    std::vector<double> W(static_cast<std::size_t>(m) * w, 0.0);
    for (int i = 0; i < m; ++i) {
      const double * Ki = &K_[static_cast<std::size_t>(i) * N_];
      double * Wi = &W[static_cast<std::size_t>(i) * w];
      double r = srhs_[i];
      for (int j = 0; j < N_; ++j) {
        Wi[m + j] = Ki[j];
        if (where_[j] < 0) r -= Ki[j] * v_[j];
      }
      for (int k = 0; k < m; ++k) Wi[k] = Ki[basis_[k]];
      Wi[m + N_] = r;
    }
    for (int k = 0; k < m; ++k) {
      int p = k;
      for (int i = k + 1; i < m; ++i)
        if (std::fabs(W[static_cast<std::size_t>(i) * w + k]) >
            std::fabs(W[static_cast<std::size_t>(p) * w + k]))
          p = i;
      if (std::fabs(W[static_cast<std::size_t>(p) * w + k]) < 1e-12) return false;
      if (p != k)
        for (int j = 0; j < w; ++j)
          std::swap(W[static_cast<std::size_t>(p) * w + j], W[static_cast<std::size_t>(k) * w + j]);
      double * Wk = &W[static_cast<std::size_t>(k) * w];
      const double piv = Wk[k];
      for (int j = 0; j < w; ++j) Wk[j] /= piv;
      for (int i = 0; i < m; ++i) {
        if (i == k) continue;
        double * Wi = &W[static_cast<std::size_t>(i) * w];
        const double f = Wi[k];
        if (f == 0.0) continue;
        for (int j = 0; j < w; ++j) Wi[j] -= f * Wk[j];
      }
    }
    // row k of the reduced system belongs to the basis column k
    for (int k = 0; k < m; ++k) {
      const double * Wk = &W[static_cast<std::size_t>(k) * w];
      for (int j = 0; j < N_; ++j) T(k, j) = Wk[m + j];
      v_[basis_[k]] = Wk[m + N_];
    }
    pivots_ = 0;
    return true;
  }

  // x clipped to its bounds; kSolved's two conditions on the original data (see the top).
  bool certify(const double * c, double gap, double feasibility) {
    const int n = n_, m = m_;
    double primal = 0.0;
    for (int j = 0; j < n; ++j) {
      x_[j] = std::fmin(std::fmax(v_[j], lower_[j]), upper_[j]);
      primal += c[j] * x_[j];
    }
    double worst = 0.0;
    for (int i = 0; i < m; ++i) {
      double r = -rhs_[i];
      for (int j = 0; j < n; ++j) r += rows_[static_cast<std::size_t>(i) * n + j] * x_[j];
      worst = std::fmax(worst, i < ra_ ? r : std::fabs(r));
    }
    if (worst > feasibility * size_) return false;
    // the multipliers of the scaled rows are -d of their slacks; undo both scalings
    std::vector<double> y(m), red(c, c + n);
    double dual = 0.0;
    for (int i = 0; i < m; ++i) {
      y[i] = -d_[n + i] * gamma_ / scale_[i];
      if (i < ra_) y[i] = std::fmax(y[i], 0.0);
      dual += y[i] * rhs_[i];
      for (int j = 0; j < n; ++j) red[j] -= y[i] * rows_[static_cast<std::size_t>(i) * n + j];
    }
    for (int j = 0; j < n; ++j) {
      if (red[j] > 0.0)
        dual += red[j] * upper_[j];
      else if (red[j] < 0.0)
        dual += red[j] * lower_[j];
    }
    return std::isfinite(dual) && dual - primal <= gap;
  }
};

}  // namespace lp
