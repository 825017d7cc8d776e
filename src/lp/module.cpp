// The 2-D iterative projection of Bretl and Lall at C speed, its support LPs solved by the DAQP
// that casadi ships. Every LP's answer is checked (bounds and rows to 1e-9 of their size); when
// one is not, or DAQP gives up (it does on some queries along a face's normal), the ring is
// returned empty with the flag and the Python side (optimizer/dynamics/projection.py) projects
// with its own checked LPs instead.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <vector>

extern "C" {
#include <daqp/api.h>
}

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using Matrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Vector = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Out2 = nb::ndarray<nb::numpy, double, nb::ndim<2>>;

constexpr double kFree = 1e30;
constexpr int kEquality = 5;

// The feasible set lower <= x <= upper, A x <= b, E x = e, as DAQP wants it (bounds first).
struct Set {
  int n = 0, rows = 0;  // rows: the general rows of A and E
  std::vector<double> H, A, bu, bl;
  std::vector<int> sense;
  DAQPSettings settings{};

  Set(int n_, const double * lower, const double * upper, int ra, const double * Ain,
      const double * b, int re, const double * Ein, const double * e) {
    n = n_;
    rows = ra + re;
    H.assign(static_cast<std::size_t>(n) * n, 0.0);
    A.resize(static_cast<std::size_t>(rows) * n);
    for (int i = 0; i < ra; ++i)
      for (int j = 0; j < n; ++j) A[i * n + j] = Ain[i * n + j];
    for (int i = 0; i < re; ++i)
      for (int j = 0; j < n; ++j) A[(ra + i) * n + j] = Ein[i * n + j];
    bu.resize(n + rows);
    bl.resize(n + rows);
    sense.assign(n + rows, 0);
    for (int j = 0; j < n; ++j) {
      bu[j] = std::fmin(upper[j], kFree);
      bl[j] = std::fmax(lower[j], -kFree);
    }
    for (int i = 0; i < ra; ++i) {
      bu[n + i] = b[i];
      bl[n + i] = -kFree;
    }
    for (int i = 0; i < re; ++i) {
      bu[n + ra + i] = bl[n + ra + i] = e[i];
      sense[n + ra + i] = kEquality;
    }
    daqp_default_settings(&settings);
    settings.eps_prox = 1e-2;  // an LP: proximal-point iterations on a regularised QP
    settings.eta_prox = 1e-12;
    settings.iter_limit = 200;  // those it settles take 10 to 40; beyond, Python takes over
  }

  // max c'x: the flag (1 solved), x and the multipliers in `x`, `lam`.
  int maximize(const double * c, double * x, double * lam) {
    std::vector<double> f(c, c + n);
    for (double & v : f) v = -v;
    std::vector<int> s = sense;  // DAQP marks the active set in it
    DAQPProblem qp{n, n + rows, n, H.data(), f.data(), A.data(), bu.data(), bl.data(), s.data()};
    DAQPResult result{};
    result.x = x;
    result.lam = lam;
    DAQPSettings local = settings;
    daqp_quadprog(&result, &qp, &local);
    return result.exitflag;
  }
};

// Bretl and Lall's projection of {Jp tau + c : box, G tau <= h} onto the plane (Jp is 2 x k):
// the ring of support points (counter-clockwise) and the queries, or an empty ring with the
// failing flag (the Python side then works it out with its own checked path).
nb::tuple polygon(const Matrix & Jp, const Vector & center, const Vector & lower,
                  const Vector & upper, const Matrix & G, const Vector & h, double tol,
                  int max_queries, double angle) {
  const std::size_t k = lower.shape(0);
  if (Jp.shape(0) != 2 || Jp.shape(1) != k) throw std::invalid_argument("Jp: 2 x k");
  if (upper.shape(0) != k || center.shape(0) != 2 || (G.shape(0) && G.shape(1) != k) ||
      h.shape(0) != G.shape(0))
    throw std::invalid_argument("inconsistent LP dimensions");
  Set set(static_cast<int>(k), lower.data(), upper.data(), static_cast<int>(G.shape(0)), G.data(),
          h.data(), 0, nullptr, nullptr);
  std::vector<double> x(k), lam(k + set.rows), c(k);
  int queries = 0, flag = 1;
  auto support = [&](double wx, double wy, double & px, double & py) {
    const double norm = std::hypot(wx, wy);
    wx /= norm;
    wy /= norm;
    for (std::size_t j = 0; j < k; ++j) c[j] = Jp(0, j) * wx + Jp(1, j) * wy;
    ++queries;
    flag = set.maximize(c.data(), x.data(), lam.data());
    if (flag != 1) return false;
    // the bounds and rows hold to 1e-9 of their size, else the Python path decides
    double worst = 0.0, size = 1.0;
    for (std::size_t j = 0; j < k; ++j) {
      worst = std::fmax(worst, std::fmax(set.bl[j] - x[j], x[j] - set.bu[j]));
    }
    for (int i = 0; i < set.rows; ++i) {
      double r = 0.0;
      for (std::size_t j = 0; j < k; ++j) r += set.A[i * k + j] * x[j];
      worst = std::fmax(worst, r - set.bu[k + i]);
      size = std::fmax(size, std::fabs(set.bu[k + i]));
    }
    if (worst > 1e-9 * size) {
      flag = -100;
      return false;
    }
    px = center(0);
    py = center(1);
    for (std::size_t j = 0; j < k; ++j) {
      px += Jp(0, j) * x[j];
      py += Jp(1, j) * x[j];
    }
    return true;
  };
  std::vector<double> rx, ry;
  std::vector<char> confirmed;
  for (int i = 0; i < 3; ++i) {
    const double a = 2.0 * M_PI * i / 3.0 + angle;
    double px, py;
    if (!support(std::cos(a), std::sin(a), px, py)) break;
    rx.push_back(px);
    ry.push_back(py);
    confirmed.push_back(0);
  }
  std::size_t i = 0;
  while (flag == 1 && rx.size() >= 2 && queries < max_queries) {
    std::size_t open = 0;
    for (char v : confirmed) open += !v;
    if (!open) break;
    i %= rx.size();
    if (confirmed[i]) {
      ++i;
      continue;
    }
    const std::size_t j = (i + 1) % rx.size();
    const double ex = rx[j] - rx[i], ey = ry[j] - ry[i], len = std::hypot(ex, ey);
    if (len <= tol) {  // a repeated point
      rx.erase(rx.begin() + j);
      ry.erase(ry.begin() + j);
      confirmed.erase(confirmed.begin() + j);
      continue;
    }
    const double nx = ey / len, ny = -ex / len;
    double px, py;
    if (!support(nx, ny, px, py)) break;
    if (nx * (px - rx[i]) + ny * (py - ry[i]) > tol) {
      rx.insert(rx.begin() + i + 1, px);
      ry.insert(ry.begin() + i + 1, py);
      confirmed.insert(confirmed.begin() + i + 1, 0);
    } else {
      confirmed[i] = 1;
    }
  }
  if (flag != 1 || queries >= max_queries) rx.clear();
  const std::size_t v = rx.size();
  auto * ring = new double[2 * v + 1];
  for (std::size_t r = 0; r < v; ++r) {
    ring[2 * r] = rx[r];
    ring[2 * r + 1] = ry[r];
  }
  nb::capsule owner(ring, [](void * p) noexcept { delete[] static_cast<double *>(p); });
  return nb::make_tuple(Out2(ring, {v, 2}, owner), queries, flag);
}

// Eq F3's LP, max alpha s.t. Jp tau + c = alpha u, the box and G tau <= h, over (tau, alpha):
// (x, multipliers, flag); the Python side checks x and takes over when the flag is not 1.
nb::tuple capability(const Matrix & Jp, const Vector & center, const Vector & u,
                     const Vector & lower, const Vector & upper, const Matrix & G,
                     const Vector & h) {
  const std::size_t m = Jp.shape(0), k = Jp.shape(1), r = G.shape(0), n = k + 1;
  if (center.shape(0) != m || u.shape(0) != m || lower.shape(0) != k || upper.shape(0) != k ||
      (r && G.shape(1) != k) || h.shape(0) != r)
    throw std::invalid_argument("inconsistent LP dimensions");
  std::vector<double> lo(n), up(n), A(r * n, 0.0), E(m * n), e(m);
  for (std::size_t j = 0; j < k; ++j) {
    lo[j] = lower(j);
    up[j] = upper(j);
  }
  lo[k] = -kFree;
  up[k] = kFree;
  for (std::size_t i = 0; i < r; ++i)
    for (std::size_t j = 0; j < k; ++j) A[i * n + j] = G(i, j);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < k; ++j) E[i * n + j] = Jp(i, j);
    E[i * n + k] = -u(i);
    e[i] = -center(i);
  }
  Set set(static_cast<int>(n), lo.data(), up.data(), static_cast<int>(r), A.data(), h.data(),
          static_cast<int>(m), E.data(), e.data());
  set.settings.iter_limit = 60;  // those it settles take 10 to 40: give up early, Python takes over
  std::vector<double> c(n, 0.0);
  c[k] = 1.0;
  auto * x = new double[n];
  auto * lam = new double[n + r + m];
  const int flag = set.maximize(c.data(), x, lam);
  nb::capsule fx(x, [](void * p) noexcept { delete[] static_cast<double *>(p); });
  nb::capsule fl(lam, [](void * p) noexcept { delete[] static_cast<double *>(p); });
  using Out1 = nb::ndarray<nb::numpy, double, nb::ndim<1>>;
  return nb::make_tuple(Out1(x, {n}, fx), Out1(lam, {n + r + m}, fl), flag);
}

}  // namespace

NB_MODULE(_lp, m) {
  m.doc() = "The 2-D projection of Bretl and Lall and the capability LP, by DAQP.";
  m.def("polygon", &polygon, "Jp"_a, "center"_a, "lower"_a, "upper"_a, "G"_a, "h"_a, "tol"_a,
        "max_queries"_a, "angle"_a);
  m.def("capability", &capability, "Jp"_a, "center"_a, "u"_a, "lower"_a, "upper"_a, "G"_a,
        "h"_a);
}
