#include "cutflow/flatten/discrete_conformal.h"

#include "cutflow/geometry/operators.h"
#include "cutflow/solve/linear_solver.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <unordered_map>

namespace cutflow {

namespace {

// Angles and cotangents of every face in the metric ℓ̃ = ℓ e^{(u_i+u_j)/2}; corner k is opposite
// the edge F(f,k+1)–F(f,k+2). False if a triangle inequality fails (strictly) anywhere.
struct Metric {
  Eigen::MatrixX3d length;  // per face, the edge opposite corner k
  Eigen::MatrixX3d angle;
  Eigen::MatrixX3d cot;
};

// The angle at corner k from side lengths only (half-angle formula, accurate unless the triangle
// is a sliver, where any length-based angle inherits the lengths' rounding).
double length_angle(const double l[3], int k) {
  const double s = 0.5 * (l[0] + l[1] + l[2]);
  const double d[3] = {s - l[0], s - l[1], s - l[2]};
  return 2 * std::atan(std::sqrt(d[(k + 1) % 3] * d[(k + 2) % 3] / (s * d[k])));
}

// Per face and corner: the 3D angle from the vectors (atan2, accurate for any shape) minus the
// length-based one of the 3D lengths. evaluate() adds it to the length-based angle of the new
// lengths, so at u = 0 the angles are the 3D ones exactly and, as u moves, the rounding of a
// sliver's length-based angle cancels to first order (a near-developable chart of slivers
// otherwise lays out its boundary edges up to 1e-5 off their lengths).
Eigen::MatrixX3d angle_corrections(const TriangleMesh& tm, const Eigen::MatrixX3d& l0) {
  Eigen::MatrixX3d c(tm.num_faces(), 3);
  for (int f = 0; f < tm.num_faces(); ++f) {
    const double l[3] = {l0(f, 0), l0(f, 1), l0(f, 2)};
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = tm.V.row(tm.F(f, k));
      const Eigen::Vector3d a = Eigen::Vector3d(tm.V.row(tm.F(f, (k + 1) % 3))) - p;
      const Eigen::Vector3d b = Eigen::Vector3d(tm.V.row(tm.F(f, (k + 2) % 3))) - p;
      const double exact = std::atan2(a.cross(b).norm(), a.dot(b));
      const double by_length = length_angle(l, k);
      c(f, k) = by_length == by_length ? exact - by_length : 0.0;
    }
  }
  return c;
}

bool evaluate(const TriangleMesh& tm, const Eigen::MatrixX3d& l0,
              const Eigen::MatrixX3d& correction, const Eigen::VectorXd& u, Metric& m) {
  const int nf = tm.num_faces();
  m.length.resize(nf, 3);
  m.angle.resize(nf, 3);
  m.cot.resize(nf, 3);
  for (int f = 0; f < nf; ++f) {
    double l[3];
    for (int k = 0; k < 3; ++k)
      l[k] = l0(f, k) * std::exp(0.5 * (u[tm.F(f, (k + 1) % 3)] + u[tm.F(f, (k + 2) % 3)]));
    const double s = 0.5 * (l[0] + l[1] + l[2]);
    const double d[3] = {s - l[0], s - l[1], s - l[2]};
    if (!(d[0] > 0 && d[1] > 0 && d[2] > 0)) return false;
    const double area = std::sqrt(s * d[0] * d[1] * d[2]);
    if (!(area > 0)) return false;
    for (int k = 0; k < 3; ++k) {
      m.length(f, k) = l[k];
      // Half-angle formula: tan(α/2) = sqrt((s−b)(s−c) / (s(s−a))), accurate for any shape.
      m.angle(f, k) =
          2 * std::atan(std::sqrt(d[(k + 1) % 3] * d[(k + 2) % 3] / (s * d[k]))) + correction(f, k);
      const double b = l[(k + 1) % 3], c = l[(k + 2) % 3];
      m.cot(f, k) = (b * b + c * c - l[k] * l[k]) / (4 * area);
    }
  }
  return true;
}

// Interior angle defect Σα − 2π (0 on fixed vertices).
Eigen::VectorXd defect(const TriangleMesh& tm, const std::vector<char>& fixed, const Metric& m) {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(tm.num_vertices());
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) g[tm.F(f, k)] += m.angle(f, k);
  for (int i = 0; i < tm.num_vertices(); ++i) g[i] = fixed[i] ? 0.0 : g[i] - 2 * M_PI;
  return g;
}

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
         static_cast<std::uint32_t>(std::max(a, b));
}

// Lays the metric out face by face (breadth first across interior edges): a vertex is placed
// once, from the first face that reaches it. For a flat metric on a disk every order gives the
// same positions up to rounding. Returns false if some face was never reached.
bool lay_out(const TriangleMesh& tm, const Metric& m, Eigen::MatrixX2d& uv) {
  const int nf = tm.num_faces(), n = tm.num_vertices();
  std::unordered_map<std::uint64_t, std::vector<int>> edge_faces;
  edge_faces.reserve(3 * static_cast<size_t>(nf));
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) edge_faces[edge_key(tm.F(f, k), tm.F(f, (k + 1) % 3))].push_back(f);
  uv = Eigen::MatrixX2d::Zero(n, 2);
  std::vector<char> placed(n, 0), done(nf, 0);
  if (nf == 0) return true;
  {
    const int a = tm.F(0, 0), b = tm.F(0, 1);
    uv.row(a) << 0, 0;
    uv.row(b) << m.length(0, 2), 0;  // edge F0–F1 is opposite corner 2
    placed[a] = placed[b] = 1;
  }
  std::deque<int> queue = {0};
  done[0] = 1;
  int reached = 1;
  while (!queue.empty()) {
    const int f = queue.front();
    queue.pop_front();
    // Place the corner not yet placed from a placed edge i→j (face order i, j, k).
    for (int k = 0; k < 3; ++k) {
      const int vk = tm.F(f, k);
      if (placed[vk]) continue;
      const int vi = tm.F(f, (k + 1) % 3), vj = tm.F(f, (k + 2) % 3);
      if (!placed[vi] || !placed[vj]) continue;
      const Eigen::RowVector2d e = uv.row(vj) - uv.row(vi);
      const double len = e.norm();
      if (!(len > 0)) return false;
      // Intersection of the circles of radius ℓ_ik about vi and ℓ_jk about vj, on the left of
      // vi→vj (face order vi, vj, vk is counter-clockwise): lengths only, so the placed triangle
      // has exactly two of its lengths whatever the rounding of the first two vertices.
      const double lik = m.length(f, (k + 2) % 3);  // edge vi–vk is opposite corner vj
      const double ljk = m.length(f, (k + 1) % 3);  // edge vj–vk is opposite corner vi
      const double a = (lik * lik - ljk * ljk + len * len) / (2 * len);
      const double h = std::sqrt(std::max(lik * lik - a * a, 0.0));
      const Eigen::RowVector2d d = e / len;
      uv.row(vk) = uv.row(vi) + a * d + h * Eigen::RowVector2d(-d.y(), d.x());
      placed[vk] = 1;
    }
    for (int k = 0; k < 3; ++k)
      for (int g : edge_faces[edge_key(tm.F(f, k), tm.F(f, (k + 1) % 3))])
        if (!done[g]) {
          done[g] = 1;
          ++reached;
          queue.push_back(g);
        }
  }
  return reached == nf;
}

}  // namespace

DiscreteConformalResult discrete_conformal_map(const TriangleMesh& tm,
                                               const std::vector<char>& fixed,
                                               const Eigen::VectorXd& u0,
                                               const DiscreteConformalOptions& options) {
  DiscreteConformalResult r;
  const int n = tm.num_vertices(), nf = tm.num_faces();
  r.u = u0;
  Eigen::MatrixX3d l0(nf, 3);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      l0(f, k) = (tm.V.row(tm.F(f, (k + 1) % 3)) - tm.V.row(tm.F(f, (k + 2) % 3))).norm();
  std::vector<int> index(n, -1);
  int ni = 0;
  for (int i = 0; i < n; ++i)
    if (!fixed[i]) index[i] = ni++;
  const Eigen::MatrixX3d correction = angle_corrections(tm, l0);
  Metric m;
  if (!evaluate(tm, l0, correction, r.u, m)) {
    // The linear u can be too steep for a sliver; u = 0 inside (the 3D metric there) is a valid
    // start whenever the fixed values are, and the line search then keeps every triangle valid.
    for (int i = 0; i < n; ++i)
      if (!fixed[i]) r.u[i] = 0;
    if (!evaluate(tm, l0, correction, r.u, m)) {
      r.note = "the start violates a triangle inequality";
      return r;
    }
  }
  Eigen::VectorXd g = defect(tm, fixed, m);
  r.max_angle_defect = g.cwiseAbs().maxCoeff();
  PositiveDefiniteSolver solver;
  solver.set_context("discrete conformal map");
  solver.set_simplicial(true);
  bool analyzed = false;
  std::vector<Triplet> t;
  t.reserve(9 * static_cast<size_t>(nf));
  while (r.max_angle_defect > options.tolerance && ni > 0) {
    if (r.iterations >= options.max_iterations) {
      r.note = "Newton did not converge in " + std::to_string(options.max_iterations) +
               " iterations (angle defect " + std::to_string(r.max_angle_defect) + ")";
      return r;
    }
    ++r.iterations;
    // Hessian: the cotan Laplacian of the new metric on the free vertices (lower triangle is
    // enough for the solver, but the whole pattern is kept so every iteration has the same one).
    t.clear();
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) {
        const int a = index[tm.F(f, (k + 1) % 3)], b = index[tm.F(f, (k + 2) % 3)];
        const double w = 0.5 * m.cot(f, k);
        if (a >= 0) t.emplace_back(a, a, w);
        if (b >= 0) t.emplace_back(b, b, w);
        if (a >= 0 && b >= 0) {
          t.emplace_back(a, b, -w);
          t.emplace_back(b, a, -w);
        }
      }
    SparseMatrix H(ni, ni);
    H.setFromTriplets(t.begin(), t.end());
    Eigen::VectorXd rhs(ni);
    for (int i = 0; i < n; ++i)
      if (index[i] >= 0) rhs[index[i]] = g[i];
    Eigen::VectorXd step;
    try {
      if (!analyzed) solver.analyze(H);
      analyzed = true;
      solver.factorize(H);
      step = solver.solve(rhs);  // Newton: L δ = Σα − 2π
    } catch (const std::exception& e) {
      r.note = std::string("Newton system failed: ") + e.what();
      return r;
    }
    // Backtracking: the energy is convex along the step, its slope −g(t)·δ; a step is taken when
    // the slope is still ≤ 0 (the energy fell all the way) or the largest defect fell.
    const double slope0 = -rhs.dot(step);
    double tstep = 1;
    bool taken = false;
    for (int tries = 0; tries < 12 && !taken; ++tries, tstep *= 0.5) {
      Eigen::VectorXd u = r.u;
      for (int i = 0; i < n; ++i)
        if (index[i] >= 0) u[i] += tstep * step[index[i]];
      Metric mt;
      if (!evaluate(tm, l0, correction, u, mt)) continue;
      const Eigen::VectorXd gt = defect(tm, fixed, mt);
      double slope = 0;
      for (int i = 0; i < n; ++i)
        if (index[i] >= 0) slope -= gt[i] * step[index[i]];
      const double worst = gt.cwiseAbs().maxCoeff();
      if ((slope <= 0 && slope0 < 0) || worst < r.max_angle_defect) {
        r.u = std::move(u);
        m = std::move(mt);
        g = gt;
        r.max_angle_defect = worst;
        taken = true;
      }
    }
    if (!taken) {
      r.note =
          "Newton line search failed (angle defect " + std::to_string(r.max_angle_defect) + ")";
      return r;
    }
  }
  if (!lay_out(tm, m, r.uv) || !r.uv.allFinite()) {
    r.note = "layout did not reach every face";
    return r;
  }
  r.face_log_area.resize(nf);
  for (int f = 0; f < nf; ++f) {
    // Heron in the product form 16A² = (a+b+c)(−a+b+c)(a−b+c)(a+b−c), old over new lengths.
    const auto area2 = [](double a, double b, double c) {
      return (a + b + c) * (-a + b + c) * (a - b + c) * (a + b - c);
    };
    r.face_log_area[f] = 0.5 * std::log(area2(m.length(f, 0), m.length(f, 1), m.length(f, 2)) /
                                        area2(l0(f, 0), l0(f, 1), l0(f, 2)));
  }
  r.converged = true;
  return r;
}

}  // namespace cutflow
