#include "cutflow/flatten/isometric_map.h"

#include "cutflow/core/errors.h"
#include "cutflow/flatten/distortion_metrics.h"
#include "cutflow/flatten/flatten_disk.h"
#include "cutflow/solve/linear_solver.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

namespace cutflow {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A face of the energy: weight A_f / ΣA, the inverse of its rest edge matrix and dJ/dx.
struct FaceTerm {
  int v[3];
  double weight;
  Eigen::Matrix2d Bm;  // inverse of [p1 − p0, p2 − p0] in the face's own frame
  Eigen::Matrix<double, 4, 6>
      D;  // vec(J) = D x_f, vec = (J00, J01, J10, J11), x_f = (u0 v0 u1 v1 u2 v2)
};

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

Eigen::Matrix2d jacobian(const FaceTerm& t, const Eigen::MatrixX2d& x) {
  Eigen::Matrix2d Ds;
  Ds.col(0) = (x.row(t.v[1]) - x.row(t.v[0])).transpose();
  Ds.col(1) = (x.row(t.v[2]) - x.row(t.v[0])).transpose();
  return Ds * t.Bm;
}

// |J|²(1 + det⁻²) = σ1² + σ2² + σ1⁻² + σ2⁻²; +∞ for det ≤ 0.
double face_energy(const Eigen::Matrix2d& J) {
  const double det = J.determinant();
  if (!(det > 0)) return kInf;
  return J.squaredNorm() * (1 + 1 / (det * det));
}

}  // namespace

Eigen::Matrix4d symmetric_dirichlet_projected_hessian(const Eigen::Matrix2d& J) {
  // J = U Σ Vᵀ with U, V rotations (det J > 0). The energy Ψ = Σ σᵢ² + σᵢ⁻² is isotropic, so its
  // Hessian in J has the eigenvectors of Smith, de Goes & Kim 2019 (Analytic eigensystems for
  // isotropic distortion energies): the scalings u₁v₁ᵀ, u₂v₂ᵀ with ∂²Ψ/∂σᵢ² = 2 + 6σᵢ⁻⁴ (Ψ is
  // separable), the twist (u₂v₁ᵀ − u₁v₂ᵀ)/√2 with (Ψ₁ + Ψ₂)/(σ₁ + σ₂) and the flip
  // (u₂v₁ᵀ + u₁v₂ᵀ)/√2 with (Ψ₁ − Ψ₂)/(σ₁ − σ₂), Ψᵢ = 2σᵢ − 2σᵢ⁻³. Only the twist's can be
  // negative: it is clamped at 0, which is the projection onto the PSD cone.
  Eigen::JacobiSVD<Eigen::Matrix2d> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix2d U = svd.matrixU(), V = svd.matrixV();
  if (U.determinant() < 0) {  // det J > 0, so det V < 0 too: one sign from each
    U.col(1) *= -1;
    V.col(1) *= -1;
  }
  const double s1 = svd.singularValues()[0], s2 = svd.singularValues()[1];
  const double c1 = 1 / (s1 * s1 * s1), c2 = 1 / (s2 * s2 * s2);
  const double lambda[4] = {2 + 6 * c1 / s1, 2 + 6 * c2 / s2,
                            std::max(0.0, 2 - 2 * (c1 + c2) / (s1 + s2)),
                            2 + 2 * (s1 * s1 + s1 * s2 + s2 * s2) * c1 * c2};
  const Eigen::Vector2d u1 = U.col(0), u2 = U.col(1), v1 = V.col(0), v2 = V.col(1);
  const double r = std::sqrt(0.5);
  const Eigen::Matrix2d Q[4] = {u1 * v1.transpose(), u2 * v2.transpose(),
                                r * (u2 * v1.transpose() - u1 * v2.transpose()),
                                r * (u2 * v1.transpose() + u1 * v2.transpose())};
  Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector4d q(Q[k](0, 0), Q[k](0, 1), Q[k](1, 0), Q[k](1, 1));  // vec, row-major
    H += lambda[k] * q * q.transpose();
  }
  return H;
}

namespace {

// Gradient and the PSD-projected Hessian of face_energy in vec(J).
void face_derivatives(const Eigen::Matrix2d& J, Eigen::Vector4d& grad, Eigen::Matrix4d& hess) {
  const Eigen::Vector4d j(J(0, 0), J(0, 1), J(1, 0), J(1, 1));
  const double det = J.determinant(), n = j.squaredNorm();
  const Eigen::Vector4d gdet(j[3], -j[2], -j[1], j[0]);
  const double g = 1 + 1 / (det * det);
  const Eigen::Vector4d gg = -2 / (det * det * det) * gdet;
  grad = 2 * g * j + n * gg;
  hess = symmetric_dirichlet_projected_hessian(J);
}

// The lower triangle of the Hessian's pattern (2 unknowns per vertex), with the value slots each
// face's 6×6 block and each vertex's 2×2 block write to (−1: above the diagonal).
struct HessianPattern {
  SparseMatrix matrix;
  std::vector<std::array<int, 36>> face_slots;   // (a, b) at 6a + b, a/b = 2·corner + coordinate
  std::vector<std::array<int, 3>> vertex_slots;  // (0,0), (1,0), (1,1) of the vertex's block
  std::vector<int> diagonal;                     // per row

  HessianPattern(int n, const std::vector<FaceTerm>& faces) {
    std::vector<Triplet> trip;
    trip.reserve(21 * faces.size() + 3 * static_cast<size_t>(n));
    for (int v = 0; v < n; ++v) {
      trip.emplace_back(2 * v, 2 * v, 0.0);
      trip.emplace_back(2 * v + 1, 2 * v, 0.0);
      trip.emplace_back(2 * v + 1, 2 * v + 1, 0.0);
    }
    for (const FaceTerm& t : faces)
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b) {
          const int i = 2 * t.v[a / 2] + a % 2, j = 2 * t.v[b / 2] + b % 2;
          if (i >= j) trip.emplace_back(i, j, 0.0);
        }
    matrix.resize(2 * n, 2 * n);
    matrix.setFromTriplets(trip.begin(), trip.end());
    matrix.makeCompressed();
    const auto slot = [&](int i, int j) {  // i ≥ j
      const int* begin = matrix.innerIndexPtr() + matrix.outerIndexPtr()[j];
      const int* end = matrix.innerIndexPtr() + matrix.outerIndexPtr()[j + 1];
      return static_cast<int>(std::lower_bound(begin, end, i) - matrix.innerIndexPtr());
    };
    face_slots.resize(faces.size());
    for (size_t f = 0; f < faces.size(); ++f)
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b) {
          const int i = 2 * faces[f].v[a / 2] + a % 2, j = 2 * faces[f].v[b / 2] + b % 2;
          face_slots[f][6 * a + b] = i >= j ? slot(i, j) : -1;
        }
    vertex_slots.resize(n);
    diagonal.resize(2 * static_cast<size_t>(n));
    for (int v = 0; v < n; ++v) {
      vertex_slots[v] = {slot(2 * v, 2 * v), slot(2 * v + 1, 2 * v), slot(2 * v + 1, 2 * v + 1)};
      diagonal[2 * v] = vertex_slots[v][0];
      diagonal[2 * v + 1] = vertex_slots[v][2];
    }
  }
};

// The boundary barrier: boundary vertex i against boundary edge e = (b[e], b[e+1]).
struct Barrier {
  std::vector<int> loop;
  double eps = 0;     // ε
  double weight = 0;  // w ε² / ΣA
  std::vector<char> on_boundary;

  // Calls visit(i, e, d, t, n̂) for every pair closer than ε (d > 0); returns false if some pair
  // touches (d = 0).
  template <class Visit>
  bool pairs(const Eigen::MatrixX2d& x, Visit visit) const {
    const int nb = static_cast<int>(loop.size());
    if (eps <= 0 || nb < 4) return true;
    double mean = 0;
    for (int e = 0; e < nb; ++e) mean += (x.row(loop[(e + 1) % nb]) - x.row(loop[e])).norm();
    const double h = std::max(eps, mean / nb);
    std::unordered_map<std::uint64_t, std::vector<int>> grid;
    auto key = [](long i, long j) {
      return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(i)) << 32) |
             static_cast<std::uint32_t>(j);
    };
    auto cell = [&](double v) { return static_cast<long>(std::floor(v / h)); };
    for (int e = 0; e < nb; ++e) {
      const Eigen::RowVector2d a = x.row(loop[e]), b = x.row(loop[(e + 1) % nb]);
      const long i0 = cell(std::min(a.x(), b.x()) - eps), i1 = cell(std::max(a.x(), b.x()) + eps);
      const long j0 = cell(std::min(a.y(), b.y()) - eps), j1 = cell(std::max(a.y(), b.y()) + eps);
      if ((i1 - i0 + 1) * (j1 - j0 + 1) > 4096) continue;  // a far outlier edge: skipped
      for (long i = i0; i <= i1; ++i)
        for (long j = j0; j <= j1; ++j) grid[key(i, j)].push_back(e);
    }
    for (int k = 0; k < nb; ++k) {
      const Eigen::Vector2d p = x.row(loop[k]).transpose();
      const auto it = grid.find(key(cell(p.x()), cell(p.y())));
      if (it == grid.end()) continue;
      for (int e : it->second) {
        if (e == k || (e + 1) % nb == k) continue;
        const Eigen::Vector2d a = x.row(loop[e]).transpose(),
                              b = x.row(loop[(e + 1) % nb]).transpose();
        const Eigen::Vector2d ab = b - a;
        const double l2 = ab.squaredNorm();
        const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
        const Eigen::Vector2d r = p - (a + t * ab);
        const double d = r.norm();
        if (d >= eps) continue;
        if (!(d > 0)) return false;
        visit(k, e, d, t, Eigen::Vector2d(r / d));
      }
    }
    return true;
  }
  double b(double d) const { return weight * (eps / d - 1) * (eps / d - 1); }
  double db(double d) const { return weight * 2 * (eps / d - 1) * (-eps / (d * d)); }
  double ddb(double d) const {
    return weight * (2 * eps * eps / std::pow(d, 4) + 4 * eps * (eps / d - 1) / std::pow(d, 3));
  }
};

struct Problem {
  const TriangleMesh& disk;
  std::vector<FaceTerm> faces;
  Barrier barrier;

  // The energy (mean symmetric Dirichlet + barrier); +∞ if a face is flipped or two boundary
  // parts touch. `sd` gets the symmetric Dirichlet part alone.
  double energy(const Eigen::MatrixX2d& x, double* sd = nullptr, int* active = nullptr) const {
    double e = 0;
    for (const FaceTerm& t : faces) {
      const double fe = face_energy(jacobian(t, x));
      if (fe == kInf) return kInf;
      e += t.weight * fe;
    }
    if (sd) *sd = e;
    double eb = 0;
    int n = 0;
    const bool ok = barrier.pairs(x, [&](int, int, double d, double, const Eigen::Vector2d&) {
      eb += barrier.b(d);
      ++n;
    });
    if (active) *active = n;
    return ok ? e + eb : kInf;
  }
};

// Signed area ×2 of face f under x + α p is c0 + c1 α + c2 α²: the first α > 0 where it vanishes
// for a face with positive area now (+∞ if none).
double first_collapse(const TriangleMesh& tm, const Eigen::MatrixX2d& x,
                      const Eigen::MatrixX2d& p) {
  double best = kInf;
  for (int f = 0; f < tm.num_faces(); ++f) {
    const int i = tm.F(f, 0), j = tm.F(f, 1), k = tm.F(f, 2);
    const Eigen::Vector2d e1 = (x.row(j) - x.row(i)).transpose(),
                          e2 = (x.row(k) - x.row(i)).transpose();
    const Eigen::Vector2d q1 = (p.row(j) - p.row(i)).transpose(),
                          q2 = (p.row(k) - p.row(i)).transpose();
    const double c0 = cross2(e1, e2);
    if (!(c0 > 0)) continue;
    const double c1 = cross2(e1, q2) + cross2(q1, e2), c2 = cross2(q1, q2);
    double root = kInf;
    if (std::abs(c2) <= 1e-14 * (std::abs(c1) + c0)) {
      if (c1 < 0) root = -c0 / c1;
    } else {
      const double disc = c1 * c1 - 4 * c2 * c0;
      if (disc >= 0) {
        const double s = std::sqrt(disc);
        // Roots via the stable formula; keep the smallest positive one.
        const double qq = -0.5 * (c1 + (c1 >= 0 ? s : -s));
        for (double r : {qq / c2, qq != 0 ? c0 / qq : kInf})
          if (r > 0) root = std::min(root, r);
      }
    }
    best = std::min(best, root);
  }
  return best;
}

bool boundary_is_simple(const Eigen::MatrixX2d& uv, const std::vector<int>& loop) {
  Eigen::MatrixX2d P(loop.size(), 2);
  for (size_t i = 0; i < loop.size(); ++i) P.row(static_cast<Eigen::Index>(i)) = uv.row(loop[i]);
  return polygon_is_simple(P);
}

}  // namespace

IsometricMapResult isometric_map(const TriangleMesh& disk, const Eigen::MatrixX2d& start,
                                 const std::vector<int>& boundary,
                                 const IsometricMapOptions& options) {
  const int n = disk.num_vertices();
  CUTFLOW_CHECK(start.rows() == n, "isometric_map: start has " + std::to_string(start.rows()) +
                                       " rows for " + std::to_string(n) + " vertices");
  IsometricMapResult r;
  r.uv = start;
  Problem pb{disk, {}, {}};
  double area = 0;
  double lmax = 0;
  for (int f = 0; f < disk.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      lmax = std::max(lmax, (disk.V.row(disk.F(f, k)) - disk.V.row(disk.F(f, (k + 1) % 3))).norm());
  for (int f = 0; f < disk.num_faces(); ++f) {
    const Eigen::Vector3d p0 = disk.V.row(disk.F(f, 0)), p1 = disk.V.row(disk.F(f, 1)),
                          p2 = disk.V.row(disk.F(f, 2));
    const Eigen::Vector3d e1 = p1 - p0, e2 = p2 - p0;
    const double A = 0.5 * e1.cross(e2).norm();
    if (!(A > 1e-12 * lmax * lmax))
      continue;  // degenerate in 3D: no Jacobian (the flip check still covers it)
    const Eigen::Vector3d ax = e1.normalized();
    const Eigen::Vector3d ay = (e2 - e2.dot(ax) * ax).normalized();
    Eigen::Matrix2d Dm;
    Dm << e1.norm(), e2.dot(ax), 0, e2.dot(ay);
    FaceTerm t;
    for (int k = 0; k < 3; ++k) t.v[k] = disk.F(f, k);
    t.weight = A;
    t.Bm = Dm.inverse();
    t.D.setZero();
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        const int row = 2 * i + j;
        t.D(row, 2 * 1 + i) = t.Bm(0, j);
        t.D(row, 2 * 2 + i) = t.Bm(1, j);
        t.D(row, 2 * 0 + i) = -t.Bm(0, j) - t.Bm(1, j);
      }
    pb.faces.push_back(t);
    area += A;
  }
  if (pb.faces.empty() || !(area > 0)) {
    r.note = "no non-degenerate face";
    return r;
  }
  for (FaceTerm& t : pb.faces) t.weight /= area;
  const int nb = static_cast<int>(boundary.size());
  double lb = 0;
  for (int i = 0; i < nb; ++i)
    lb += (disk.V.row(boundary[(i + 1) % nb]) - disk.V.row(boundary[i])).norm();
  pb.barrier.loop = boundary;
  pb.barrier.eps = nb > 0 ? options.barrier_distance * lb / nb : 0;
  pb.barrier.weight = options.barrier_weight * pb.barrier.eps * pb.barrier.eps / area;

  if (count_flipped_faces(disk, start) > 0 || !boundary_is_simple(start, boundary)) {
    r.note = "the start map is not injective; kept as it is";
    pb.energy(start, &r.energy_start);
    r.energy = r.energy_start;
    return r;
  }
  // The barrier must not push apart what the start map already has close together (sharp
  // boundary corners, narrow gaps): ε shrinks below half the closest non-adjacent pair of the
  // start.
  pb.barrier.pairs(start, [&](int, int, double d, double, const Eigen::Vector2d&) {
    pb.barrier.eps = std::min(pb.barrier.eps, 0.5 * d);
  });
  pb.barrier.weight = options.barrier_weight * pb.barrier.eps * pb.barrier.eps / area;
  Eigen::MatrixX2d x = start;
  double sd = 0;
  double E = pb.energy(x, &sd, &r.barrier_pairs);
  r.energy_start = sd;
  if (E == kInf) {  // a face with det J ≤ 0 in doubles that the exact test let through
    r.note = "the start map has a face of zero area in floating point; kept as it is";
    r.energy = r.energy_start;
    return r;
  }
  r.started = true;

  // The Hessian's lower triangle in a pattern fixed once: every face's 6×6 block (each vertex's
  // own 2×2 block included, which also takes the barrier's terms). Each iteration writes its
  // values in place, so CHOLMOD's analysis is reused and nothing is sorted again.
  const HessianPattern pattern(n, pb.faces);
  SparseMatrix H = pattern.matrix;
  PositiveDefiniteSolver solver;
  solver.set_context("isometric map");
  solver.set_simplicial(2 * n < 20000);  // measured on spot: supernodal is 2-3x slower here
  using Clock = std::chrono::steady_clock;
  const auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  for (int it = 0; it < options.max_iterations; ++it) {
    auto t_phase = Clock::now();
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(2 * n);
    double* h = H.valuePtr();
    std::fill(h, h + H.nonZeros(), 0.0);
    for (size_t fi = 0; fi < pb.faces.size(); ++fi) {
      const FaceTerm& t = pb.faces[fi];
      Eigen::Vector4d gJ;
      Eigen::Matrix4d hJ;
      face_derivatives(jacobian(t, x), gJ, hJ);
      const Eigen::Matrix<double, 6, 1> g6 = t.weight * t.D.transpose() * gJ;
      const Eigen::Matrix<double, 6, 6> h6 = t.weight * t.D.transpose() * hJ * t.D;
      const std::array<int, 36>& slot = pattern.face_slots[fi];
      for (int a = 0; a < 6; ++a) {
        grad[2 * t.v[a / 2] + a % 2] += g6[a];
        for (int b = 0; b < 6; ++b)
          if (slot[6 * a + b] >= 0) h[slot[6 * a + b]] += h6(a, b);
      }
    }
    const Barrier& bar = pb.barrier;
    bar.pairs(x, [&](int k, int e, double d, double tt, const Eigen::Vector2d& nh) {
      const int vs[3] = {boundary[k], boundary[e], boundary[(e + 1) % nb]};
      const double c[3] = {1.0, -(1 - tt), -tt};
      const double db = bar.db(d), ddb = bar.ddb(d);
      for (int m = 0; m < 3; ++m) {
        const std::array<int, 3>& slot = pattern.vertex_slots[vs[m]];  // (0,0), (1,0), (1,1)
        for (int a = 0; a < 2; ++a) grad[2 * vs[m] + a] += db * c[m] * nh[a];
        const double w = ddb * c[m] * c[m];
        h[slot[0]] += w * nh[0] * nh[0];
        h[slot[1]] += w * nh[1] * nh[0];
        h[slot[2]] += w * nh[1] * nh[1];
      }
    });
    r.assembly_seconds += seconds_since(t_phase);
    t_phase = Clock::now();
    double mean_diagonal = 0;
    for (int d : pattern.diagonal) mean_diagonal += std::abs(h[d]);
    const double mu = 1e-8 * mean_diagonal / (2 * n) + 1e-300;
    Eigen::VectorXd step;
    for (double shift = mu, added = 0;; shift *= 100) {
      for (int d : pattern.diagonal) h[d] += shift - added;
      added = shift;
      try {
        solver.factorize(H);
        step = solver.solve(Eigen::VectorXd(-grad));
        break;
      } catch (const SolverError&) {
        if (shift > 1e6 * mu + 1) throw;
      }
    }
    r.solve_seconds += seconds_since(t_phase);
    t_phase = Clock::now();
    Eigen::MatrixX2d p(n, 2);
    for (int v = 0; v < n; ++v) p.row(v) << step[2 * v], step[2 * v + 1];
    const double slope = grad.dot(step);
    if (!(slope < 0)) {
      r.converged = true;  // no descent direction left: a stationary point
      break;
    }
    double alpha = std::min(1.0, 0.8 * first_collapse(disk, x, p));
    bool accepted = false;
    Eigen::MatrixX2d trial;
    double E_trial = kInf, sd_trial = 0;
    for (int ls = 0; ls < 60 && alpha > 1e-16; ++ls, alpha *= 0.5) {
      trial = x + alpha * p;
      ++r.line_search_trials;
      E_trial = pb.energy(trial, &sd_trial);
      if (!(E_trial <= E + 1e-4 * alpha * slope)) continue;
      if (count_flipped_faces(disk, trial) > 0 || !boundary_is_simple(trial, boundary)) continue;
      accepted = true;
      break;
    }
    r.line_search_seconds += seconds_since(t_phase);
    if (!accepted) {
      r.note = "line search stalled after " + std::to_string(it) + " iterations";
      break;
    }
    const double decrease = E - E_trial;
    x = trial;
    E = E_trial;
    sd = sd_trial;
    ++r.iterations;
    if (decrease < options.tolerance) {
      r.converged = true;
      break;
    }
  }
  r.uv = x;
  r.energy = sd;
  pb.energy(x, nullptr, &r.barrier_pairs);
  if (!r.uv.allFinite()) throw SolverError("isometric_map: non-finite UV");
  return r;
}

}  // namespace cutflow
