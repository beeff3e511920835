#include "conformal_newton.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <deque>

namespace cutflow::conformal {

double length_angle(const double l[3], int k) {
  const double s = 0.5 * (l[0] + l[1] + l[2]);
  const double d[3] = {s - l[0], s - l[1], s - l[2]};
  // tan(α/2) = sqrt((s−b)(s−c) / (s(s−a))), accurate for any shape.
  return 2 * std::atan(std::sqrt(d[(k + 1) % 3] * d[(k + 2) % 3] / (s * d[k])));
}

std::vector<std::array<double, 3>> angle_corrections(const TriangleMesh& tm) {
  std::vector<std::array<double, 3>> c(tm.num_faces());
  for (int f = 0; f < tm.num_faces(); ++f) {
    double l[3];
    for (int k = 0; k < 3; ++k)
      l[k] = (tm.V.row(tm.F(f, (k + 1) % 3)) - tm.V.row(tm.F(f, (k + 2) % 3))).norm();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = tm.V.row(tm.F(f, k));
      const Eigen::Vector3d a = Eigen::Vector3d(tm.V.row(tm.F(f, (k + 1) % 3))) - p;
      const Eigen::Vector3d b = Eigen::Vector3d(tm.V.row(tm.F(f, (k + 2) % 3))) - p;
      const double by_length = length_angle(l, k);
      c[f][k] = by_length == by_length ? std::atan2(a.cross(b).norm(), a.dot(b)) - by_length : 0.0;
    }
  }
  return c;
}

bool measure(Faces& m, const std::vector<std::array<double, 3>>& correction,
             const std::vector<char>& original) {
  const size_t nf = m.fv.size();
  m.angle.resize(nf);
  m.cot.resize(nf);
  for (size_t f = 0; f < nf; ++f) {
    const double* l = m.length[f].data();
    const double s = 0.5 * (l[0] + l[1] + l[2]);
    const double d[3] = {s - l[0], s - l[1], s - l[2]};
    if (!(d[0] > 0 && d[1] > 0 && d[2] > 0)) return false;
    const double area = std::sqrt(s * d[0] * d[1] * d[2]);
    if (!(area > 0)) return false;
    const bool corrected = original.empty() || original[f];
    for (int k = 0; k < 3; ++k) {
      m.angle[f][k] = length_angle(l, k) + (corrected ? correction[f][k] : 0.0);
      const double b = l[(k + 1) % 3], c = l[(k + 2) % 3];
      m.cot[f][k] = (b * b + c * c - l[k] * l[k]) / (4 * area);
    }
  }
  return true;
}

Eigen::VectorXd angle_defect(const Faces& m, const std::vector<char>& fixed) {
  const int n = static_cast<int>(fixed.size());
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  for (size_t f = 0; f < m.fv.size(); ++f)
    for (int k = 0; k < 3; ++k) g[m.fv[f][k]] += m.angle[f][k];
  for (int i = 0; i < n; ++i) g[i] = fixed[i] ? 0.0 : g[i] - 2 * M_PI;
  return g;
}

bool lay_out(const Faces& m, const std::vector<std::array<int, 3>>& across, int n,
             Eigen::MatrixX2d& uv) {
  const int nf = static_cast<int>(m.fv.size());
  uv = Eigen::MatrixX2d::Zero(n, 2);
  if (nf == 0) return true;
  std::vector<char> placed(n, 0), done(nf, 0);
  {
    const int a = m.fv[0][0], b = m.fv[0][1];
    if (a == b) return false;
    uv.row(a) << 0, 0;
    uv.row(b) << m.length[0][2], 0;  // edge fv0–fv1 is opposite corner 2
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
      const int vk = m.fv[f][k];
      if (placed[vk]) continue;
      const int vi = m.fv[f][(k + 1) % 3], vj = m.fv[f][(k + 2) % 3];
      if (!placed[vi] || !placed[vj]) continue;
      const Eigen::RowVector2d e = uv.row(vj) - uv.row(vi);
      const double len = e.norm();
      if (!(len > 0)) return false;
      // Lengths only, so the placed triangle has exactly two of its lengths whatever the
      // rounding of the first two vertices.
      const double lik = m.length[f][(k + 2) % 3];  // edge vi–vk is opposite corner vj
      const double ljk = m.length[f][(k + 1) % 3];  // edge vj–vk is opposite corner vi
      const double a = (lik * lik - ljk * ljk + len * len) / (2 * len);
      const double h = std::sqrt(std::max(lik * lik - a * a, 0.0));
      const Eigen::RowVector2d d = e / len;
      uv.row(vk) = uv.row(vi) + a * d + h * Eigen::RowVector2d(-d.y(), d.x());
      placed[vk] = 1;
    }
    for (int k = 0; k < 3; ++k) {
      const int g = across[f][k];
      if (g >= 0 && !done[g]) {
        done[g] = 1;
        ++reached;
        queue.push_back(g);
      }
    }
  }
  return reached == nf;
}

bool newton_step(const Faces& m, const Eigen::VectorXd& defect, const std::vector<int>& index,
                 int free_vertices, PositiveDefiniteSolver& solver, Eigen::VectorXd& step,
                 std::string& note) {
  // The cotan Laplacian of the metric on the free vertices; the whole pattern is kept (not only
  // the lower triangle), so a triangulation that does not change keeps one pattern and the
  // solver its one symbolic analysis (factorize() analyzes again when the pattern changes).
  std::vector<Triplet> t;
  t.reserve(12 * m.fv.size());
  for (size_t f = 0; f < m.fv.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = index[m.fv[f][(k + 1) % 3]], b = index[m.fv[f][(k + 2) % 3]];
      const double w = 0.5 * m.cot[f][k];
      if (a >= 0) t.emplace_back(a, a, w);
      if (b >= 0) t.emplace_back(b, b, w);
      if (a >= 0 && b >= 0) {
        t.emplace_back(a, b, -w);
        t.emplace_back(b, a, -w);
      }
    }
  SparseMatrix H(free_vertices, free_vertices);
  H.setFromTriplets(t.begin(), t.end());
  Eigen::VectorXd rhs(free_vertices);
  for (int i = 0; i < static_cast<int>(index.size()); ++i)
    if (index[i] >= 0) rhs[index[i]] = defect[i];
  try {
    solver.factorize(H);
    step = solver.solve(rhs);  // L δ = Σα − 2π
  } catch (const std::exception& e) {
    note = std::string("Newton system failed: ") + e.what();
    return false;
  }
  return true;
}

}  // namespace cutflow::conformal
