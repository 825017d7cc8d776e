// The friction polytopes' LP work at C speed, on the dense simplex of simplex.hpp (each answer
// certified by weak duality there): the 2-D iterative projection of Bretl and Lall, its 3-D
// counterpart by incremental convex hull, and the capability LP. Wherever an LP is not certified,
// or the hull cannot be kept consistent, a call returns a failing flag and the Python side
// (optimizer/dynamics/projection.py, optimizer/dynamics/lp.py) works it out on its checked path.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

#include <array>
#include <cmath>
#include <csetjmp>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include "simplex.hpp"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using Matrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Vector = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

constexpr int kFlat = -6, kHull = -7, kQueries = -8;

template <class T>
nb::ndarray<nb::numpy, T, nb::ndim<2>> matrix(const std::vector<T> & data, std::size_t cols) {
  const std::size_t rows = cols ? data.size() / cols : 0;
  auto * out = new T[data.size() + 1];
  std::copy(data.begin(), data.end(), out);
  nb::capsule owner(out, [](void * p) noexcept { delete[] static_cast<T *>(p); });
  return nb::ndarray<nb::numpy, T, nb::ndim<2>>(out, {rows, cols}, owner);
}

template <class T>
nb::ndarray<nb::numpy, T, nb::ndim<1>> vector(const std::vector<T> & data) {
  auto * out = new T[data.size() + 1];
  std::copy(data.begin(), data.end(), out);
  nb::capsule owner(out, [](void * p) noexcept { delete[] static_cast<T *>(p); });
  return nb::ndarray<nb::numpy, T, nb::ndim<1>>(out, {data.size()}, owner);
}

// The support oracle of {Jp tau + center : lower <= tau <= upper, G tau <= h}: one simplex,
// warm-started from query to query (it keeps its own copy of Jp and center). Python holds one
// for a projection's batches (support(W): the support points of the unit rows of W, and the flag
// (1, or the LP of some row was not certified: the points are then empty)); the compiled loops
// below ask it point by point.
class Support {
 public:
  Support(const Matrix & Jp, const Vector & center, const Vector & lower, const Vector & upper,
          const Matrix & G, const Vector & h, double gap)
      : m_(Jp.shape(0)), k_(Jp.shape(1)), Jp_(Jp.data(), Jp.data() + m_ * k_),
        center_(center.data(), center.data() + center.shape(0)),
        simplex_(static_cast<int>(k_), lower.data(), upper.data(), static_cast<int>(G.shape(0)),
                 G.data(), h.data(), 0, nullptr, nullptr),
        gap_(gap), c_(k_) {
    if (lower.shape(0) != k_ || upper.shape(0) != k_ || center.shape(0) != m_ ||
        (G.shape(0) && G.shape(1) != k_) || h.shape(0) != G.shape(0))
      throw std::invalid_argument("inconsistent LP dimensions");
  }

  int queries = 0, flag = lp::kSolved;

  // The support point along the unit w (m entries) in p; false when the LP was not certified.
  bool point(const double * w, double * p) {
    for (std::size_t j = 0; j < k_; ++j) {
      c_[j] = 0.0;
      for (std::size_t i = 0; i < m_; ++i) c_[j] += Jp_[i * k_ + j] * w[i];
    }
    ++queries;
    flag = simplex_.maximize(c_.data(), gap_);
    if (flag != lp::kSolved) return false;
    const auto & x = simplex_.x();
    for (std::size_t i = 0; i < m_; ++i) {
      p[i] = center_[i];
      for (std::size_t j = 0; j < k_; ++j) p[i] += Jp_[i * k_ + j] * x[j];
    }
    return true;
  }

  nb::tuple operator()(const Matrix & W) {
    if (W.shape(1) != m_) throw std::invalid_argument("W: one direction a row");
    std::vector<double> points(W.shape(0) * m_);
    bool ok = true;
    for (std::size_t r = 0; r < W.shape(0) && ok; ++r) ok = point(&W(r, 0), &points[r * m_]);
    if (!ok) points.clear();
    return nb::make_tuple(matrix(points, m_), flag);
  }

 private:
  std::size_t m_, k_;
  std::vector<double> Jp_, center_;
  lp::Simplex simplex_;
  double gap_;
  std::vector<double> c_;
};

// Bretl and Lall's projection onto the plane (Jp is 2 x k): (corners, normals, offsets, queries,
// flag), the corners counter-clockwise, edge r from corner r to the next; the arrays are empty
// unless the flag is 1 (kFlat: fewer than three corners).
nb::tuple polygon(const Matrix & Jp, const Vector & center, const Vector & lower,
                  const Vector & upper, const Matrix & G, const Vector & h, double tol,
                  int max_queries, double angle) {
  if (Jp.shape(0) != 2) throw std::invalid_argument("Jp: 2 x k");
  Support support(Jp, center, lower, upper, G, h, 0.01 * tol);
  std::vector<double> rx, ry;
  std::vector<char> confirmed;
  bool ok = true;
  for (int i = 0; i < 3 && ok; ++i) {
    const double a = 2.0 * M_PI * i / 3.0 + angle, w[2] = {std::cos(a), std::sin(a)};
    double p[2];
    ok = support.point(w, p);
    if (!ok) break;
    rx.push_back(p[0]);
    ry.push_back(p[1]);
    confirmed.push_back(0);
  }
  std::size_t i = 0;
  while (ok && rx.size() >= 2 && support.queries < max_queries) {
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
    const double w[2] = {ey / len, -ex / len};
    double p[2];
    ok = support.point(w, p);
    if (!ok) break;
    if (w[0] * (p[0] - rx[i]) + w[1] * (p[1] - ry[i]) > tol) {
      rx.insert(rx.begin() + i + 1, p[0]);
      ry.insert(ry.begin() + i + 1, p[1]);
      confirmed.insert(confirmed.begin() + i + 1, 0);
    } else {
      confirmed[i] = 1;
    }
  }
  int flag = ok ? lp::kSolved : support.flag;
  if (ok && support.queries >= max_queries) flag = kQueries;
  // the corners: the ring's points off the line through their neighbours (by more than tol),
  // each with the outward normal of the edge it starts and that edge's offset
  std::vector<double> corners, normals, offsets;
  if (flag == lp::kSolved) {
    const std::size_t v = rx.size();
    for (std::size_t r = 0; r < v; ++r) {
      const std::size_t a = (r + v - 1) % v, b = (r + 1) % v;
      const double ex = rx[b] - rx[a], ey = ry[b] - ry[a];
      const double cross = ex * (ry[r] - ry[a]) - ey * (rx[r] - rx[a]);
      if (std::fabs(cross) > tol * std::hypot(ex, ey)) corners.insert(corners.end(), {rx[r], ry[r]});
    }
    const std::size_t c = corners.size() / 2;
    if (c < 3) flag = kFlat;
    for (std::size_t r = 0; r < c && flag == lp::kSolved; ++r) {
      const std::size_t b = (r + 1) % c;
      const double ex = corners[2 * b] - corners[2 * r], ey = corners[2 * b + 1] - corners[2 * r + 1];
      const double len = std::hypot(ex, ey);
      normals.insert(normals.end(), {ey / len, -ex / len});
      offsets.push_back((ey * corners[2 * r] - ex * corners[2 * r + 1]) / len);
    }
    if (flag != lp::kSolved) corners.clear();
  }
  return nb::make_tuple(matrix(corners, 2), matrix(normals, 2), vector(offsets),
                        support.queries, flag);
}

// The incremental convex hull of the support points, kept by qhull (reentrant, with its default
// merging of coplanar facets: a facet of the polytope is one facet here, not a fan of triangles).
// Every qhull call that can fail runs under its setjmp, in a frame with nothing to unwind.
struct Qhull {
  qhT context{};
  qhT * qh = &context;
  bool alive = false;

  static FILE * sink() {
    static thread_local FILE * file = std::fopen("/dev/null", "w");
    return file;
  }

  // The hull of the first points (kept: qhull refers to them); false when they are flat.
  bool start(double * points, int n) {
    qh_zero(qh, sink());
    char options[] = "qhull";
    alive = true;
    return !qh_new_qhull(qh, 3, n, points, False, options, nullptr, sink());
  }

  // Adds the point (kept by the caller) when it is outside the hull; false on a qhull error.
  bool add(double * point) {
    qh->NOerrexit = False;
    if (setjmp(qh->errexit)) {
      qh->NOerrexit = True;
      return false;
    }
    boolT outside = False;
    realT distance = 0.0;
    facetT * facet = qh_findbestfacet(qh, point, qh_ALL, &distance, &outside);
    const boolT ok = outside ? qh_addpoint(qh, point, facet, False) : True;
    qh->NOerrexit = True;
    return ok;
  }

  // The facets' outward planes (n'x <= offset inside) with their ids, and the vertices (qhull
  // keeps a point inside a facet as a coplanar point, not a vertex). Every vertex is kept: a
  // corner test on merged facets' normals drops real corners where facets meet at tiny angles.
  void read(std::vector<std::array<double, 4>> & planes, std::vector<unsigned> & ids,
            std::vector<double> * corners) {
    planes.clear();
    ids.clear();
    facetT * facet;
    FORALLfacets {
      planes.push_back({facet->normal[0], facet->normal[1], facet->normal[2], -facet->offset});
      ids.push_back(facet->id);
    }
    if (!corners) return;
    vertexT * vertex;
    FORALLvertices corners->insert(corners->end(), vertex->point, vertex->point + 3);
  }

  ~Qhull() {
    if (!alive) return;
    qh_freeqhull(qh, !qh_ALL);
    int curlong, totlong;
    qh_memfreeshort(qh, &curlong, &totlong);
  }
};

// The 3-D projection, the counterpart of Bretl and Lall's: the hull of the support points found
// so far (inside the polytope), each facet not yet confirmed queried along its outward normal; a
// support value beyond the facet (by more than tol) adds that point to the hull, one within tol
// confirms the facet as a supporting plane. Rounds until every facet is confirmed. Returns
// (corners, normals, offsets, queries, flag): the offsets are the support values; the arrays
// are empty unless flag is 1 (kFlat: the first points span no volume; kHull: qhull failed).
nb::tuple polyhedron(const Matrix & Jp, const Vector & center, const Vector & lower,
                     const Vector & upper, const Matrix & G, const Vector & h,
                     const Matrix & first, double tol, int max_queries) {
  if (Jp.shape(0) != 3 || first.shape(1) != 3) throw std::invalid_argument("Jp: 3 x k");
  Support support(Jp, center, lower, upper, G, h, 0.01 * tol);
  std::vector<double> initial;
  std::deque<std::array<double, 3>> added;  // stable addresses: qhull keeps pointers to them
  std::vector<std::array<double, 4>> planes;
  std::vector<unsigned> ids;
  // the facets confirmed, by id, with the normal they had and the support value along it
  std::unordered_map<unsigned, std::array<double, 4>> confirmed;
  Qhull hull;
  auto finish = [&](int flag) {
    std::vector<double> corners, normals, offsets;
    if (flag == lp::kSolved) {
      hull.read(planes, ids, &corners);
      for (std::size_t f = 0; f < planes.size(); ++f) {
        normals.insert(normals.end(), planes[f].begin(), planes[f].begin() + 3);
        offsets.push_back(confirmed.at(ids[f])[3]);
      }
    }
    return nb::make_tuple(matrix(corners, 3), matrix(normals, 3), vector(offsets),
                          support.queries, flag);
  };
  for (std::size_t i = 0; i < first.shape(0); ++i) {
    const double w[3] = {first(i, 0), first(i, 1), first(i, 2)};
    double p[3];
    if (!support.point(w, p)) return finish(support.flag);
    initial.insert(initial.end(), p, p + 3);
  }
  if (!hull.start(initial.data(), static_cast<int>(first.shape(0)))) return finish(kFlat);
  std::vector<std::array<double, 3>> found;
  while (true) {
    hull.read(planes, ids, nullptr);
    found.clear();
    for (std::size_t f = 0; f < planes.size(); ++f) {
      const auto & plane = planes[f];
      const auto known = confirmed.find(ids[f]);
      if (known != confirmed.end()) {  // the same plane as when it was confirmed (merges move one)
        const auto & was = known->second;
        if (std::fabs(was[0] - plane[0]) + std::fabs(was[1] - plane[1]) +
                    std::fabs(was[2] - plane[2]) <= 1e-12 &&
            was[3] <= plane[3] + tol)
          continue;
      }
      if (support.queries >= max_queries) return finish(kQueries);
      std::array<double, 3> p;
      if (!support.point(plane.data(), p.data())) return finish(support.flag);
      const double along = plane[0] * p[0] + plane[1] * p[1] + plane[2] * p[2];
      if (along - plane[3] > tol)
        found.push_back(p);
      else
        confirmed[ids[f]] = {plane[0], plane[1], plane[2], std::fmax(along, plane[3])};
    }
    if (found.empty()) break;
    for (const auto & p : found) {
      added.push_back(p);
      if (!hull.add(added.back().data())) return finish(kHull);
    }
  }
  return finish(lp::kSolved);
}

// Eq F3's LP, max alpha s.t. Jp tau + c = alpha u, the box and G tau <= h, over (tau, alpha):
// (x, flag), x certified (rows and bounds to 1e-9 of the data's size, the duality gap to 1e-10
// of alpha's bound) when the flag is 1; the Python side takes over otherwise. Alpha is bounded
// by the set's extent, |alpha| <= |c| + sum_j |Jp_j| max(|lower_j|, |upper_j|) (+1), so that the
// certificate is finite.
nb::tuple capability(const Matrix & Jp, const Vector & center, const Vector & u,
                     const Vector & lower, const Vector & upper, const Matrix & G,
                     const Vector & h) {
  const std::size_t m = Jp.shape(0), k = Jp.shape(1), r = G.shape(0), n = k + 1;
  if (center.shape(0) != m || u.shape(0) != m || lower.shape(0) != k || upper.shape(0) != k ||
      (r && G.shape(1) != k) || h.shape(0) != r)
    throw std::invalid_argument("inconsistent LP dimensions");
  std::vector<double> lo(n), up(n), A(r * n, 0.0), E(m * n), e(m), c(n, 0.0);
  double bound = 1.0, size = 0.0;
  for (std::size_t i = 0; i < m; ++i) size += center(i) * center(i);
  bound += std::sqrt(size);
  for (std::size_t j = 0; j < k; ++j) {
    lo[j] = lower(j);
    up[j] = upper(j);
    double column = 0.0;
    for (std::size_t i = 0; i < m; ++i) column += Jp(i, j) * Jp(i, j);
    bound += std::sqrt(column) * std::fmax(std::fabs(lo[j]), std::fabs(up[j]));
  }
  lo[k] = -bound;
  up[k] = bound;
  for (std::size_t i = 0; i < r; ++i)
    for (std::size_t j = 0; j < k; ++j) A[i * n + j] = G(i, j);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < k; ++j) E[i * n + j] = Jp(i, j);
    E[i * n + k] = -u(i);
    e[i] = -center(i);
  }
  lp::Simplex simplex(static_cast<int>(n), lo.data(), up.data(), static_cast<int>(r), A.data(),
                      h.data(), static_cast<int>(m), E.data(), e.data());
  c[k] = 1.0;
  const int flag = simplex.maximize(c.data(), 1e-10 * bound);
  return nb::make_tuple(vector(simplex.x()), flag);
}

}  // namespace

NB_MODULE(_lp, m) {
  m.doc() = "The friction polytopes' projections and the capability LP, by a certified simplex.";
  m.def("polygon", &polygon, "Jp"_a, "center"_a, "lower"_a, "upper"_a, "G"_a, "h"_a, "tol"_a,
        "max_queries"_a, "angle"_a);
  nb::class_<Support>(m, "Support")
      .def(nb::init<const Matrix &, const Vector &, const Vector &, const Vector &, const Matrix &,
                    const Vector &, double>(),
           "Jp"_a, "center"_a, "lower"_a, "upper"_a, "G"_a, "h"_a, "gap"_a)
      .def("__call__", &Support::operator(), "W"_a);
  m.def("polyhedron", &polyhedron, "Jp"_a, "center"_a, "lower"_a, "upper"_a, "G"_a, "h"_a,
        "first"_a, "tol"_a, "max_queries"_a);
  m.def("capability", &capability, "Jp"_a, "center"_a, "u"_a, "lower"_a, "upper"_a, "G"_a,
        "h"_a);
}
